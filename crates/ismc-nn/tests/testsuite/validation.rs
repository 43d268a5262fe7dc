//! Settings that cannot make a working controller are typed errors that name the parameter.

use ismc_nn::{ConfigError, IsmcNnConfig, Problem, SVector, VelocitySource};

type Mutation = fn(&mut IsmcNnConfig<f64, 3>);

fn error_of(mutate: Mutation) -> ConfigError {
    let mut config = IsmcNnConfig::<f64, 3>::paper();
    mutate(&mut config);
    config
        .build()
        .expect_err("the mutation makes the settings invalid")
}

#[test]
fn each_bad_parameter_is_named() {
    let cases: &[(Mutation, &str, Option<usize>, Problem)] = &[
        (|c| c.k1 = 0.0, "k1", None, Problem::NotPositive),
        (|c| c.k2 = -2000.0, "k2", None, Problem::NotPositive),
        (|c| c.xi1 = 0.0, "xi1", None, Problem::NotPositive),
        (|c| c.xi2 = -1.0, "xi2", None, Problem::NotPositive),
        (|c| c.xi2 = f64::NAN, "xi2", None, Problem::NotFinite),
        (|c| c.ts = 0.0, "ts", None, Problem::NotPositive),
        (|c| c.ts = f64::INFINITY, "ts", None, Problem::NotFinite),
        (|c| c.gamma = 0.0, "gamma", None, Problem::NotPositive),
        (|c| c.v_s = -1.0, "v_s", None, Problem::NotPositive),
        (|c| c.model = None, "model", None, Problem::Missing),
        (
            |c| c.model.as_mut().map_or((), |m| m.b0 = 0.0),
            "b0",
            None,
            Problem::Zero,
        ),
        (
            |c| c.model.as_mut().map_or((), |m| m.a1 = f64::NAN),
            "a1",
            None,
            Problem::NotFinite,
        ),
        (
            |c| c.l = SVector::from([1.0, -1.0, 1.0]),
            "l",
            Some(1),
            Problem::Negative,
        ),
        (
            |c| c.w0[2] = f64::INFINITY,
            "w0",
            Some(2),
            Problem::NotFinite,
        ),
        (|c| c.km0 = -0.1, "km0", None, Problem::Negative),
        (
            |c| c.km_max = Some(0.0),
            "km_max",
            None,
            Problem::NotPositive,
        ),
        (
            |c| c.boundary_layer = Some(0.0),
            "boundary_layer",
            None,
            Problem::NotPositive,
        ),
        (|c| c.dead_zone = -1.0, "dead_zone", None, Problem::Negative),
        (
            |c| c.rest_velocity = f64::NAN,
            "rest_velocity",
            None,
            Problem::NotFinite,
        ),
        (
            |c| c.u_min = Some(f64::NEG_INFINITY),
            "u_min",
            None,
            Problem::NotFinite,
        ),
    ];
    for (mutate, name, index, problem) in cases {
        let err = error_of(*mutate);
        assert_eq!(
            (err.parameter, err.index, err.problem),
            (*name, *index, *problem),
            "{err}"
        );
        assert!(err.to_string().contains(name), "{err}");
    }
}

#[test]
fn relations_between_parameters_are_checked() {
    let err = error_of(|c| {
        c.u_min = Some(2.0);
        c.u_max = Some(-2.0);
    });
    assert_eq!(err.parameter, "u_max");
    assert_eq!(
        err.to_string(),
        "`u_max` = -2: must be greater than `u_min` = 2"
    );

    let err = error_of(|c| {
        c.km0 = 3.0;
        c.km_max = Some(1.0);
    });
    assert_eq!(err.parameter, "km0");
    assert_eq!(err.to_string(), "`km0` = 3: must not exceed `km_max` = 1");

    // At Ts = 1e-4 s the Nyquist frequency is 5000 Hz.
    let err = error_of(|c| c.velocity = VelocitySource::Estimated { cutoff_hz: 5000.0 });
    assert_eq!(err.parameter, "cutoff_hz");
    assert_eq!(err.problem, Problem::AboveNyquist { nyquist_hz: 5000.0 });

    // Ts lambda must be <= 1 (Euler would flip the weights' sign): at most 1e4 /s.
    let err = error_of(|c| c.lambda[0] = 2e4);
    assert_eq!((err.parameter, err.index), ("lambda", Some(0)));
    assert_eq!(
        err.to_string(),
        "`lambda[0]` = 20000: is too fast for the sample time: ts * value must be <= 1, so at most 10000"
    );
    let err = error_of(|c| c.km_leak = 1e5);
    assert_eq!(err.parameter, "km_leak");
}

#[test]
fn missing_model_says_it_is_required() {
    let err = error_of(|c| c.model = None);
    assert_eq!(err.to_string(), "`model` is required but was not given");
}

/// `b0` and `1 / b0` must be normal numbers of the scalar type: a `b0` of 8e307 in f64 (or
/// 1e38 in f32) would make every term of eq. (22), divided by it, subnormal.
#[test]
fn b0_and_its_reciprocal_are_normal_numbers() {
    use ismc_nn::NominalModel;
    let with_b0 = |b0: f64| {
        let mut c = IsmcNnConfig::<f64, 3>::paper();
        c.model = Some(NominalModel {
            b0,
            ..NominalModel::paper()
        });
        c.build().map(|_| ())
    };
    for b0 in [8e307, -8e307, 1e-310, f64::MIN_POSITIVE / 2.0] {
        let e = with_b0(b0).expect_err("refused");
        assert_eq!(e.parameter, "b0");
        assert!(
            matches!(e.problem, Problem::MagnitudeOutOfRange { .. }),
            "{e}"
        );
    }
    for b0 in [4e307, -4e307, 3e-308, 4940.0] {
        assert!(with_b0(b0).is_ok(), "{b0}");
    }
    let with_b0_f32 = |b0: f32| {
        let mut c = IsmcNnConfig::<f32, 3>::paper();
        c.model = Some(NominalModel {
            b0,
            ..NominalModel::paper()
        });
        c.build().map(|_| ())
    };
    assert!(with_b0_f32(1e38).is_err());
    assert!(with_b0_f32(1e37).is_ok());
}
