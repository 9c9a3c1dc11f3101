//! Supercover traversal: every grid cell a straight segment passes through.
//!
//! Amanatides–Woo stepping in grid coordinates; where the segment passes exactly through a
//! grid corner, both cells beside the corner are visited too (with length 0), so a segment
//! can never slip diagonally between two cells unchecked.

/// Visits, in order, each cell `(col, row)` (may be negative or past the edge) that the
/// segment from `(u0, v0)` to `(u1, v1)` (grid coordinates) crosses, with the fraction of the
/// segment inside it. Stops early, returning `Err`, when `visit` does.
pub(crate) fn supercover<E>(
    (u0, v0): (f64, f64),
    (u1, v1): (f64, f64),
    mut visit: impl FnMut((i64, i64), f64) -> Result<(), E>,
) -> Result<(), E> {
    let (mut cx, mut cy) = (u0.floor() as i64, v0.floor() as i64);
    let (ex, ey) = (u1.floor() as i64, v1.floor() as i64);
    let (du, dv) = (u1 - u0, v1 - v0);
    let (step_x, mut t_max_x, t_delta_x) = axis(u0, du, cx);
    let (step_y, mut t_max_y, t_delta_y) = axis(v0, dv, cy);
    let max_steps = (ex - cx).abs() + (ey - cy).abs() + 2;
    let mut t = 0.0;
    for _ in 0..=max_steps {
        let t_next = t_max_x.min(t_max_y).min(1.0);
        visit((cx, cy), t_next - t)?;
        if (cx, cy) == (ex, ey) || t_next >= 1.0 {
            return Ok(());
        }
        t = t_next;
        let gap = t_max_x - t_max_y;
        if gap.abs() <= 1e-12 {
            // Through a corner: the two side cells are touched.
            visit((cx + step_x, cy), 0.0)?;
            visit((cx, cy + step_y), 0.0)?;
            cx += step_x;
            cy += step_y;
            t_max_x += t_delta_x;
            t_max_y += t_delta_y;
        } else if gap < 0.0 {
            cx += step_x;
            t_max_x += t_delta_x;
        } else {
            cy += step_y;
            t_max_y += t_delta_y;
        }
    }
    Ok(())
}

/// Step direction, parameter of the first boundary crossing, and parameter per cell.
fn axis(p0: f64, d: f64, cell: i64) -> (i64, f64, f64) {
    if d > 0.0 {
        (1, (cell as f64 + 1.0 - p0) / d, 1.0 / d)
    } else if d < 0.0 {
        (-1, (p0 - cell as f64) / -d, -1.0 / d)
    } else {
        (0, f64::INFINITY, f64::INFINITY)
    }
}

#[cfg(test)]
mod tests {
    use super::supercover;

    fn cells(p0: (f64, f64), p1: (f64, f64)) -> Vec<((i64, i64), f64)> {
        let mut out = Vec::new();
        let _ = supercover::<()>(p0, p1, |c, f| {
            out.push((c, f));
            Ok(())
        });
        out
    }

    #[test]
    fn horizontal_segment_visits_each_column_once() {
        let v = cells((0.5, 0.5), (3.5, 0.5));
        let cs: Vec<_> = v.iter().map(|(c, _)| *c).collect();
        assert_eq!(cs, vec![(0, 0), (1, 0), (2, 0), (3, 0)]);
        let total: f64 = v.iter().map(|(_, f)| f).sum();
        assert!((total - 1.0).abs() < 1e-12);
    }

    #[test]
    fn diagonal_through_corner_visits_side_cells() {
        let cs: Vec<_> = cells((0.5, 0.5), (1.5, 1.5))
            .iter()
            .map(|(c, _)| *c)
            .collect();
        assert_eq!(cs, vec![(0, 0), (1, 0), (0, 1), (1, 1)]);
    }

    #[test]
    fn shallow_segment_is_four_connected() {
        let v = cells((0.2, 0.3), (7.9, 2.6));
        for pair in v.windows(2) {
            let ((a, b), (c, d)) = (pair[0].0, pair[1].0);
            assert!((a - c).abs() + (b - d).abs() <= 1, "{v:?}");
        }
        assert_eq!(v.last().map(|x| x.0), Some((7, 2)));
    }
}
