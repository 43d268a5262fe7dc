//! What the composite-learning tests share: configs/composite.toml edited as text, and the
//! learned curve against the least-squares floor from a CSV trace.

use std::path::Path;

use super::{mcap_messages, text, usm};

/// Runs the scenario `file` in `dir` with a CSV trace `name` and an MCAP trace `name.mcap`
/// beside it, and returns the CSV's text and the MCAP's step records.
pub fn csv_and_steps(dir: &Path, file: &str, name: &str) -> (String, Vec<serde_json::Value>) {
    let path = dir.join(name);
    let mcap = dir.join(format!("{name}.mcap"));
    let run = usm(
        &[
            "run",
            file,
            "-o",
            mcap.to_str().expect("UTF-8"),
            "--csv",
            path.to_str().expect("UTF-8"),
        ],
        dir,
    );
    assert_eq!(run.status.code(), Some(0), "{}", text(&run.stderr));
    (
        std::fs::read_to_string(&path).expect("CSV trace"),
        mcap_messages(&std::fs::read(&mcap).expect("MCAP trace"), "/usm/step"),
    )
}

/// configs/composite.toml with `replace` pairs applied (each must match once), written into
/// `dir` as `name`.
pub fn composite_with(dir: &Path, name: &str, replace: &[(&str, &str)]) -> String {
    let mut file = crate::support::shipped("composite.toml");
    for (from, to) in replace {
        assert_eq!(file.matches(from).count(), 1, "composite.toml: {from}");
        file = file.replace(from, to);
    }
    let path = dir.join(name);
    std::fs::write(&path, file).expect("write the scenario");
    path.to_str().expect("UTF-8").to_owned()
}

/// The learned curve's RMS distance to the true friction over the rows of a CSV trace,
/// `F(v_k)` (its `friction`) against `W.Phi(v_k) sign(v_k)` with the last row's `W` and
/// `Phi_i = (1 - exp(-|v| / v_s))^(i-1)` of eq. (3); the least-squares floor, the RMS residual
/// of the best such curve (normal equations solved here by Cramer's rule); and the last row's
/// `da1`, `da0`, `db0` if it has them.
pub fn learned_floor_and_errors(csv: &str, v_s: f64) -> (f64, f64, Option<[f64; 3]>) {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let col = |name: &str| header.iter().position(|c| *c == name);
    let (v, f) = (col("v").expect("v"), col("friction").expect("friction"));
    let w = ["w0", "w1", "w2"].map(|n| col(n).expect("weights"));
    let d = ["da1", "da0", "db0"].map(col);
    let rows: Vec<Vec<f64>> = lines
        .map(|l| {
            l.split(',')
                .map(|c| c.parse().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    let last = rows.last().expect("a row");
    let weights = w.map(|i| last[i]);
    let errors = d
        .iter()
        .all(Option::is_some)
        .then(|| d.map(|i| last[i.expect("a column")]));
    let basis = |v: f64| {
        let q = 1.0 - (-v.abs() / v_s).exp();
        let s = if v == 0.0 { 0.0 } else { v.signum() };
        [s, s * q, s * q * q]
    };
    let (mut ata, mut atb) = ([[0.0f64; 3]; 3], [0.0f64; 3]);
    let mut learned = 0.0;
    for r in &rows {
        let p = basis(r[v]);
        let fitted: f64 = (0..3).map(|i| weights[i] * p[i]).sum();
        learned += (r[f] - fitted).powi(2);
        for i in 0..3 {
            atb[i] += p[i] * r[f];
            for j in 0..3 {
                ata[i][j] += p[i] * p[j];
            }
        }
    }
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let whole = det(ata);
    let fit: [f64; 3] = std::array::from_fn(|k| {
        let mut m = ata;
        for (i, row) in m.iter_mut().enumerate() {
            row[k] = atb[i];
        }
        det(m) / whole
    });
    let floor: f64 = rows
        .iter()
        .map(|r| {
            let p = basis(r[v]);
            (r[f] - (0..3).map(|i| fit[i] * p[i]).sum::<f64>()).powi(2)
        })
        .sum();
    let n = rows.len() as f64;
    ((learned / n).sqrt(), (floor / n).sqrt(), errors)
}
