//! What a drawing reduces a series to: its quartiles (a box plot) and its envelope per pixel
//! column (a long line).

/// The quartiles of `sorted` (ascending, finite): p25, median, p75, with linear interpolation
/// between order statistics (position `p (n - 1)`); `None` for an empty slice.
pub fn quartiles(sorted: &[f64]) -> Option<(f64, f64, f64)> {
    let n = sorted.len();
    if n == 0 {
        return None;
    }
    let at = |p: f64| {
        let pos = p * (n - 1) as f64;
        let lo = pos.floor() as usize;
        let hi = pos.ceil() as usize;
        let frac = pos - lo as f64;
        sorted[lo] + (sorted[hi] - sorted[lo]) * frac
    };
    Some((at(0.25), at(0.5), at(0.75)))
}

/// Thins a series for drawing `columns` pixel columns wide over `x_range` (its `x` in
/// non-decreasing order): in each column, the first, the smallest, the largest and the last of
/// its points are kept, in their order, so the line drawn through them has the envelope of the
/// whole series. A point with a non-finite `y` (a break in the line) is kept as it is. A series
/// of at most `4 columns` points, or whose `x` decreases somewhere, is returned as it is.
pub fn decimate(points: &[(f64, f64)], x_range: (f64, f64), columns: usize) -> Vec<(f64, f64)> {
    let (x0, x1) = x_range;
    let sorted = points.windows(2).all(|w| w[0].0 <= w[1].0);
    if columns == 0 || points.len() <= 4 * columns || !sorted || x1 <= x0 {
        return points.to_vec();
    }
    let column = |x: f64| {
        let c = ((x - x0) / (x1 - x0) * columns as f64).floor();
        c.clamp(0.0, (columns - 1) as f64) as usize
    };
    let mut out = Vec::with_capacity(4 * columns + 16);
    // The points of the current column: indices of the first, smallest, largest, last.
    let mut bin: Option<(usize, [usize; 4])> = None;
    let flush = |bin: Option<(usize, [usize; 4])>, out: &mut Vec<(f64, f64)>| {
        if let Some((_, mut idx)) = bin {
            idx.sort_unstable();
            let mut last = None;
            for i in idx {
                if last != Some(i) {
                    out.push(points[i]);
                    last = Some(i);
                }
            }
        }
    };
    for (i, &(x, y)) in points.iter().enumerate() {
        if !y.is_finite() {
            flush(bin.take(), &mut out);
            out.push((x, y));
            continue;
        }
        let c = column(x);
        match &mut bin {
            Some((bc, idx)) if *bc == c => {
                if y < points[idx[1]].1 {
                    idx[1] = i;
                }
                if y > points[idx[2]].1 {
                    idx[2] = i;
                }
                idx[3] = i;
            }
            _ => {
                flush(bin.take(), &mut out);
                bin = Some((c, [i; 4]));
            }
        }
    }
    flush(bin, &mut out);
    out
}
