//! A fit from its arguments to its outcome.

use super::args::{FitArgs, VsChoice};
use super::error::FitError;
use super::format::sig;
use super::input::{read_from, read_scenario};
use super::lsq::Network;
use super::lsq::{
    PAPER_VS, PAPER_WEIGHTS, RankedFit, basis, check_nodes, errors, fit_ranked, network,
    paper_direction, paper_friction, search_vs,
};
use super::outcome::{FitOutcome, FitReport};
use super::quadrature::{Domain, Quadrature};
use std::path::Path;

/// `usm-cli fit`: reads what `args` names, fits, and compares.
pub fn run(args: &FitArgs) -> Result<FitOutcome, FitError> {
    if args.from.is_none() {
        for (flag, value) in [("--at", args.at), ("--after", args.after)] {
            if let Some(t) = value {
                return Err(FitError::usage(format!(
                    "{flag} {t} picks a time of a traced run, and no trace is given: expected \
                     fit --from TRACE.mcap {flag} {t}"
                )));
            }
        }
    }
    if let (Some(at), Some(after)) = (args.at, args.after)
        && after > at
    {
        return Err(FitError::usage(format!(
            "--after {after} is later than --at {at}: the worst sample is sought from --after \
             up to --at, so expected --after <= --at"
        )));
    }
    let from = args
        .from
        .as_deref()
        .map(|p| read_from(p, args.at))
        .transpose()?;
    let scenario = args
        .scenario
        .as_deref()
        .map(|p| read_scenario(p, &args.set))
        .transpose()?;
    if scenario.is_none() && !args.set.is_empty() {
        return Err(FitError::usage(
            "--set changes a scenario, and none is given: fit SCENARIO --set KEY=VALUE".to_owned(),
        ));
    }
    let (friction, friction_source, net) = match (&scenario, &from) {
        (Some((f, net, _)), _) => (
            f.clone(),
            format!(
                "the [plant.friction] of {}",
                args.scenario.as_deref().unwrap_or(Path::new("")).display()
            ),
            *net,
        ),
        (None, Some(tr)) => (
            tr.friction.clone(),
            format!(
                "the [plant.friction] of the trace {}",
                args.from.as_deref().unwrap_or(Path::new("")).display()
            ),
            Some((tr.learned.len(), tr.vs)),
        ),
        (None, None) => (
            paper_friction(),
            "eq. (2) with the paper's parameters (sign = \"paper\")".to_owned(),
            None,
        ),
    };
    let net = match (&from, net) {
        (Some(tr), _) => Some((tr.learned.len(), tr.vs)),
        (None, net) => net,
    };
    let nodes = args.nodes.or(net.map(|n| n.0)).unwrap_or(3);
    check_nodes(nodes)?;
    let model = friction.build().map_err(|e| {
        FitError::usage(format!("{friction_source}: {}", e.within("plant.friction")))
    })?;
    let f = |v: f64| model.steady(v);
    let (domain, domain_text) = match (&from, args.range) {
        (Some(_), Some(_)) => {
            return Err(FitError::usage(
                "--range and --from both say what to fit over: give one".to_owned(),
            ));
        }
        (Some(tr), None) => (
            Domain::Samples {
                t: tr.t.clone(),
                v: tr.v.clone(),
            },
            format!(
                "the {} velocities the run visited, t in [{}, {}] s{}",
                tr.v.len(),
                tr.t.first().copied().unwrap_or(0.0),
                tr.t.last().copied().unwrap_or(0.0),
                match tr.skipped {
                    0 => String::new(),
                    1 => " (1 sample without a finite time or velocity left out)".to_owned(),
                    k => format!(" ({k} samples without a finite time or velocity left out)"),
                }
            ),
        ),
        (None, Some(r)) => (
            Domain::Range {
                vmin: r.vmin,
                vmax: r.vmax,
            },
            format!("v uniform in [{}, {}] mm/s", sig(r.vmin), sig(r.vmax)),
        ),
        (None, None) => match scenario.as_ref().and_then(|(_, _, speeds)| speeds.as_ref()) {
            // the speeds the scenario's reference visits, at its run's samples
            Some(speeds) => (
                Domain::Samples {
                    t: speeds.t.clone(),
                    v: speeds.v.clone(),
                },
                format!(
                    "the velocities x_d' of the scenario's reference, t in [0, {}] s (|v| up \
                     to {} mm/s)",
                    sig(speeds.t.last().copied().unwrap_or(0.0)),
                    sig(speeds.v.iter().fold(0.0_f64, |m, v| m.max(v.abs())))
                ),
            ),
            None => (
                Domain::Sine,
                "v = sin(2 pi t) mm/s, t in [0, 1] s (Fig. 4)".to_owned(),
            ),
        },
    };
    let q = Quadrature::new(&domain, 1)?;
    let (vs, vs_search) = match args.vs {
        Some(VsChoice::Auto) => {
            let s = search_vs(&f, nodes, &q)?;
            (s.vs, Some(s))
        }
        Some(VsChoice::Fixed(vs)) => (vs, None),
        None => (net.map_or(PAPER_VS, |n| n.1), None),
    };
    let RankedFit { weights, rank } = fit_ranked(&f, nodes, vs, &q)?;
    let fit = Network {
        errors: errors(&f, &weights, vs, &q)?,
        weights,
        vs,
    };
    let direction = paper_direction(&friction);
    let paper_weights: Vec<f64> = PAPER_WEIGHTS.iter().map(|w| direction * w).collect();
    let paper = Network {
        errors: errors(&f, &paper_weights, PAPER_VS, &q)?,
        weights: paper_weights,
        vs: PAPER_VS,
    };
    let learned = from
        .as_ref()
        .map(|tr| -> Result<(String, Network), FitError> {
            Ok((
                tr.controller.clone(),
                Network {
                    errors: errors(&f, &tr.learned, tr.vs, &q)?,
                    weights: tr.learned.clone(),
                    vs: tr.vs,
                },
            ))
        })
        .transpose()?;
    let curve = |n: &Network| -> Result<Vec<f64>, FitError> {
        let b = basis(n.vs)?;
        Ok(q.curve_v
            .iter()
            .map(|&v| network(&b, &n.weights, v))
            .collect())
    };
    let report = FitReport {
        velocities: q.curve_v.clone(),
        times: q.timed.then(|| q.curve_s.clone()),
        friction: q.curve_v.iter().map(|&v| f(v)).collect(),
        network: curve(&fit)?,
        paper_network: Some(curve(&paper)?),
        learned_network: learned.as_ref().map(|(_, n)| curve(n)).transpose()?,
    };
    let range = match (&from, &learned) {
        (Some(tr), Some((_, n))) => super::measure::range_measure(
            &f,
            &n.weights,
            n.vs,
            nodes,
            fit.vs,
            tr.v.iter().fold(0.0, |m: f64, v| m.max(v.abs())),
        )?,
        _ => None,
    };
    let worst = match (&from, args.after) {
        (Some(tr), Some(after)) => Some(super::measure::worst_ratio(
            &f,
            &tr.t,
            &tr.v,
            &tr.w,
            tr.vs,
            (nodes, fit.vs),
            after,
        )?),
        _ => None,
    };
    Ok(FitOutcome {
        friction_source,
        friction,
        domain: domain_text,
        fit,
        vs_search,
        paper,
        paper_negated: direction < 0.0,
        learned,
        rows: q.v.len(),
        rank,
        at: match (&from, args.at) {
            (Some(tr), Some(at)) => Some((at, tr.t_scored)),
            _ => None,
        },
        range,
        worst,
        report,
    })
}
