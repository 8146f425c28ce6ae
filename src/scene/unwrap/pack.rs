//! Chart packing: one texel density for every chart, rectangles of whole texels packed
//! largest first by a bottom-left skyline, the density searched for the largest that fits.

use glam::DVec2;

use super::project::LaidChart;

/// Where a chart lies in the map, in texels: `uv · scale + offset`, after a quarter turn
/// counter-clockwise (which keeps the winding) where `turn` is the chart's height.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Placement {
    offset: DVec2,
    scale: f64,
    turn: Option<f64>,
}

impl Placement {
    /// A chart point (world units) in texels.
    pub(crate) fn apply(&self, q: DVec2) -> DVec2 {
        let q = match self.turn {
            Some(height) => DVec2::new(height - q.y, q.x),
            None => q,
        };
        q * self.scale + self.offset
    }
}

/// Steps of the density search (a factor each), and the most steps taken.
const SHRINK: f64 = 0.9;
const GROW: f64 = 1.04;
const MAX_STEPS: usize = 200;

/// Places every chart in a `size × size` map with `padding` free texels around each, at the
/// largest density the search finds that fits; `None` when none does.
pub(crate) fn pack_charts(charts: &[LaidChart], size: u32, padding: u32) -> Option<Vec<Placement>> {
    let area: f64 = charts.iter().map(|c| c.extent.x * c.extent.y).sum();
    let mut scale = match area > 0.0 {
        true => (0.5 * f64::from(size).powi(2) / area).sqrt(),
        false => 1.0,
    };
    let mut best = None;
    for _ in 0..MAX_STEPS {
        match (try_pack(charts, size, padding, scale), best.is_some()) {
            (Some(p), _) => {
                best = Some(p);
                scale *= GROW;
            }
            (None, true) => break,
            (None, false) => scale *= SHRINK,
        }
    }
    best
}

/// The skyline packing of `charts` at `scale` texels per world unit, or `None` if they do not
/// fit.
fn try_pack(charts: &[LaidChart], size: u32, padding: u32, scale: f64) -> Option<Vec<Placement>> {
    let size = u64::from(size);
    let pad = u64::from(padding);
    // Each chart's content spans [pad + ½, pad + ½ + extent·scale] in its rectangle: strictly
    // inside `inner` whole texels, so the texels it touches are padded on every side.
    let rects: Vec<(u64, u64)> = charts
        .iter()
        .map(|c| {
            let inner = |e: f64| (e * scale + 1.0).ceil() as u64;
            (inner(c.extent.x) + 2 * pad, inner(c.extent.y) + 2 * pad)
        })
        .collect();
    let mut order: Vec<usize> = (0..charts.len()).collect();
    order.sort_by(|&a, &b| {
        let (ra, rb) = (rects[a], rects[b]);
        (rb.1, rb.0).cmp(&(ra.1, ra.0)).then(a.cmp(&b))
    });
    let mut sky = Skyline::new(size);
    let mut placed = vec![
        Placement {
            offset: DVec2::ZERO,
            scale,
            turn: None,
        };
        charts.len()
    ];
    for i in order {
        // Landscape or turned upright, whichever leaves the lower top (landscape on a tie).
        let (w, h) = rects[i];
        let flat = sky.find(w, h).map(|(x, y)| (y + h, x, y, false));
        let upright = sky.find(h, w).map(|(x, y)| (y + w, x, y, true));
        let best = match (flat, upright) {
            (Some(a), Some(b)) => Some(if (b.0, b.1) < (a.0, a.1) { b } else { a }),
            (a, b) => a.or(b),
        };
        let (top, x, y, turned) = best?;
        sky.raise(x, if turned { h } else { w }, top);
        placed[i].offset = DVec2::new((x + pad) as f64 + 0.5, (y + pad) as f64 + 0.5);
        placed[i].turn = turned.then_some(charts[i].extent.y);
    }
    Some(placed)
}

/// The skyline: the top of the packed area as segments `(x, width, y)` from left to right.
struct Skyline {
    size: u64,
    segments: Vec<(u64, u64, u64)>,
}

impl Skyline {
    fn new(size: u64) -> Self {
        Skyline {
            size,
            segments: vec![(0, size, 0)],
        }
    }

    /// Places a `w × h` rectangle where [`Skyline::find`] says and returns its lower-left
    /// corner.
    #[cfg(test)]
    fn place(&mut self, w: u64, h: u64) -> Option<(u64, u64)> {
        let (x, y) = self.find(w, h)?;
        self.raise(x, w, y + h);
        Some((x, y))
    }

    /// Where a `w × h` rectangle's top is lowest (then leftmost): its lower-left corner, or
    /// `None` where it fits nowhere.
    fn find(&self, w: u64, h: u64) -> Option<(u64, u64)> {
        if w > self.size || h > self.size {
            return None;
        }
        let mut best: Option<(u64, u64, usize)> = None;
        for start in 0..self.segments.len() {
            let x = self.segments[start].0;
            if x + w > self.size {
                break;
            }
            let mut y = 0;
            let mut covered = 0;
            for seg in &self.segments[start..] {
                y = y.max(seg.2);
                covered = seg.0 + seg.1 - x;
                if covered >= w {
                    break;
                }
            }
            if covered < w || y + h > self.size {
                continue;
            }
            if best.is_none_or(|b| (y, x) < (b.1, b.0)) {
                best = Some((x, y, start));
            }
        }
        best.map(|(x, y, _)| (x, y))
    }

    /// Sets the skyline over `[x, x + w)` to `top`.
    fn raise(&mut self, x: u64, w: u64, top: u64) {
        let end = x + w;
        let mut next = Vec::with_capacity(self.segments.len() + 2);
        for &(sx, sw, sy) in &self.segments {
            if sx < x {
                next.push((sx, sw.min(x - sx), sy));
            }
        }
        next.push((x, w, top));
        for &(sx, sw, sy) in &self.segments {
            let se = sx + sw;
            if se > end {
                let from = sx.max(end);
                next.push((from, se - from, sy));
            }
        }
        // Merge neighbours at the same height.
        let mut merged: Vec<(u64, u64, u64)> = Vec::with_capacity(next.len());
        for s in next {
            match merged.last_mut() {
                Some(l) if l.2 == s.2 && l.0 + l.1 == s.0 => l.1 += s.1,
                _ => merged.push(s),
            }
        }
        self.segments = merged;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_skyline_tiles_a_square_with_four_quarters_and_refuses_a_fifth() {
        let mut sky = Skyline::new(4);
        let mut corners: Vec<_> = (0..4).map(|_| sky.place(2, 2).expect("fits")).collect();
        corners.sort_unstable();
        assert_eq!(corners, vec![(0, 0), (0, 2), (2, 0), (2, 2)]);
        assert_eq!(sky.place(1, 1), None);
    }
}
