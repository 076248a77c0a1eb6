//! Fig. 5: a 3D view of one packing, an isometric projection of the periodic cell seen from
//! the corner `(L, L, L)`, drawn with a small z-buffer renderer (plotters has no shaded
//! solids). Each block is drawn as what it is in the model (SPEC R5): the union of the
//! axis-aligned cubes of side `2r` around its spheres. An aligned block's union is one box,
//! drawn as such (split at the periodic boundary, with its edges outlined); a rotated
//! block is drawn cube by cube at its wrapped sphere centres, so its stepped faces show.
//! Faces are shaded by direction (top light, +x medium, +y dark) and each block's colour
//! is jittered slightly so that neighbours stay apart.
//!
//! The packing shown is the paper's choice (bimodal2, case I, press) when the folder has it,
//! else the group with case I and pressure whose first replica has the fewest blocks (the most
//! readable view: of a larger domain's fine and bimodal1 powders, bimodal1), else the group
//! with the fewest blocks; first replica, ties to the first group in plan order.

use super::style::{self, class_colour, class_name, ClassNames};
use super::{atomic_png, DrawResult, Figure};
use crate::report::data::{GroupData, Replica};
use packing_core::PeriodicBox;
use plotters::prelude::*;
use std::path::Path;

const W: usize = 1000;
const H: usize = 1000;
const SCALE: f64 = 540.0;

/// Orthographic isometric camera: screen `u` right, `v` up, depth toward the viewer.
#[derive(Clone, Copy)]
struct Camera {
    side: f64,
}

impl Camera {
    /// Pixel coordinates (x right, y down) and depth of a point.
    fn project(&self, p: [f64; 3]) -> (f64, f64, f64) {
        let c = 0.5 * self.side;
        let (x, y, z) = (p[0] - c, p[1] - c, p[2] - c);
        let u = (y - x) / std::f64::consts::SQRT_2;
        let v = (2.0 * z - x - y) / 6f64.sqrt();
        let d = (x + y + z) / 3f64.sqrt();
        (W as f64 / 2.0 + SCALE * u / self.side, H as f64 / 2.0 + 20.0 - SCALE * v / self.side, d)
    }
}

struct Canvas {
    rgb: Vec<[u8; 3]>,
    depth: Vec<f64>,
    set: Vec<bool>,
}

impl Canvas {
    fn new() -> Self {
        Canvas { rgb: vec![[255; 3]; W * H], depth: vec![f64::NEG_INFINITY; W * H], set: vec![false; W * H] }
    }

    /// Rasterises the parallelogram `o + s a + t b` (`s, t` in `[0, 1]`) with a flat colour;
    /// `edge` darkens a one-pixel rim.
    fn face(&mut self, cam: &Camera, o: [f64; 3], a: [f64; 3], b: [f64; 3], colour: [u8; 3], edge: bool) {
        let add = |p: [f64; 3], q: [f64; 3]| [p[0] + q[0], p[1] + q[1], p[2] + q[2]];
        let p0 = cam.project(o);
        let pa = cam.project(add(o, a));
        let pb = cam.project(add(o, b));
        let (ax, ay, ad) = (pa.0 - p0.0, pa.1 - p0.1, pa.2 - p0.2);
        let (bx, by, bd) = (pb.0 - p0.0, pb.1 - p0.1, pb.2 - p0.2);
        let det = ax * by - ay * bx;
        if det.abs() < 1e-9 {
            return;
        }
        let xs = [p0.0, pa.0, pb.0, pa.0 + bx];
        let ys = [p0.1, pa.1, pb.1, pa.1 + by];
        let x0 = xs.iter().copied().fold(f64::INFINITY, f64::min).floor().max(0.0) as usize;
        let x1 = (xs.iter().copied().fold(f64::NEG_INFINITY, f64::max).ceil() as usize).min(W - 1);
        let y0 = ys.iter().copied().fold(f64::INFINITY, f64::min).floor().max(0.0) as usize;
        let y1 = (ys.iter().copied().fold(f64::NEG_INFINITY, f64::max).ceil() as usize).min(H - 1);
        // Rim width in parameter units: one pixel along each edge.
        let (ea, eb) = (1.0 / (ax.hypot(ay)).max(1.0), 1.0 / (bx.hypot(by)).max(1.0));
        let dark = [colour[0] / 2, colour[1] / 2, colour[2] / 2];
        for py in y0..=y1 {
            for px in x0..=x1 {
                let (dx, dy) = (px as f64 + 0.5 - p0.0, py as f64 + 0.5 - p0.1);
                let s = (dx * by - dy * bx) / det;
                let t = (ax * dy - ay * dx) / det;
                if !(0.0..=1.0).contains(&s) || !(0.0..=1.0).contains(&t) {
                    continue;
                }
                let d = p0.2 + s * ad + t * bd;
                let i = py * W + px;
                if d > self.depth[i] {
                    self.depth[i] = d;
                    self.set[i] = true;
                    let rim = edge && (s < ea || s > 1.0 - ea || t < eb || t > 1.0 - eb);
                    self.rgb[i] = if rim { dark } else { colour };
                }
            }
        }
    }

    /// The three faces of the box `[lo, hi]` that face the viewer (+x, +y, +z).
    fn cuboid(&mut self, cam: &Camera, lo: [f64; 3], hi: [f64; 3], base: [f64; 3], edge: bool) {
        let d = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
        let shade = |k: f64| [(base[0] * k).min(255.0) as u8, (base[1] * k).min(255.0) as u8, (base[2] * k).min(255.0) as u8];
        self.face(cam, [lo[0], lo[1], hi[2]], [d[0], 0.0, 0.0], [0.0, d[1], 0.0], shade(1.15), edge);
        self.face(cam, [hi[0], lo[1], lo[2]], [0.0, d[1], 0.0], [0.0, 0.0, d[2]], shade(0.85), edge);
        self.face(cam, [lo[0], hi[1], lo[2]], [d[0], 0.0, 0.0], [0.0, 0.0, d[2]], shade(0.6), edge);
    }
}

/// Splits `[lo, hi)` (with `0 <= lo < L`) at the periodic boundary, as often as it crosses it (a side longer than
/// the cell crosses it more than once).
fn wrap_interval(lo: f64, hi: f64, side: f64) -> Vec<(f64, f64)> {
    let (mut lo, mut hi, mut pieces) = (lo, hi, Vec::new());
    while hi > side {
        pieces.push((lo, side));
        (lo, hi) = (0.0, hi - side);
    }
    pieces.push((lo, hi));
    pieces
}

/// The packing's picture; a monomodal powder's classes share one colour (the legend's).
fn render(rep: &Replica, monomodal: bool) -> Canvas {
    let side = rep.result.domain;
    let r = rep.result.radius;
    let domain = PeriodicBox::new(side);
    let cam = Camera { side };
    let mut canvas = Canvas::new();
    for (index, row) in rep.blocks.iter().enumerate() {
        let block = row.block();
        let c = class_colour(if monomodal { 0 } else { row.class as usize });
        // A deterministic ±8 % jitter per block.
        let jitter = 0.92 + 0.16 * ((index as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 40) as f64 / (1u64 << 24) as f64;
        let base = [f64::from(c.0) * jitter, f64::from(c.1) * jitter, f64::from(c.2) * jitter];
        if block.orientation.is_identity() {
            let spans: Vec<Vec<(f64, f64)>> = (0..3)
                .map(|a| {
                    let lo = domain.wrap(block.origin[a] - r);
                    let len = f64::from(block.shape.n[a] + 1) * r;
                    wrap_interval(lo, lo + len, side)
                })
                .collect();
            for &(x0, x1) in &spans[0] {
                for &(y0, y1) in &spans[1] {
                    for &(z0, z1) in &spans[2] {
                        canvas.cuboid(&cam, [x0, y0, z0], [x1, y1, z1], base, true);
                    }
                }
            }
        } else {
            for p in block.sphere_centres(r, &domain) {
                canvas.cuboid(&cam, [p[0] - r, p[1] - r, p[2] - r], [p[0] + r, p[1] + r, p[2] + r], base, false);
            }
        }
    }
    canvas
}

/// Picks the packing to show (the module's doc).
fn pick<'a, 'b>(groups: &'b [GroupData<'a>]) -> Option<&'b GroupData<'a>> {
    let done = || groups.iter().filter(|g| g.has_blocks());
    let is = |g: &GroupData, powder: Option<&str>| {
        powder.is_none_or(|p| g.first.powder == p) && g.first.case == "I" && g.first.pressure == "press"
    };
    // (`min_by_key` keeps the first of equal keys.)
    let blocks = |g: &&GroupData| g.replicas[0].blocks.len();
    done()
        .find(|g| is(g, Some("bimodal2")))
        .or_else(|| done().filter(|g| is(g, None)).min_by_key(blocks))
        .or_else(|| done().min_by_key(blocks))
}

/// Writes `fig5_3d.png`.
pub fn draw(root: &Path, groups: &[GroupData]) -> anyhow::Result<Option<Figure>> {
    let Some(g) = pick(groups) else { return Ok(None) };
    let rep = &g.replicas[0];
    let file = "fig5_3d.png";
    let path = root.join(file);
    atomic_png(&path, |p| plot(p, g, rep))?;
    Ok(Some(Figure {
        file: file.into(),
        title: "Fig. 5: 3D view of one packing".into(),
        caption: format!(
            "Isometric view of realization `{}` ({} blocks, φ = {:.1}%), the periodic cell seen from its corner \
             (L, L, L). Blocks are drawn as the union of their spheres' axis-aligned cubes (SPEC R5), coloured by \
             class and cut at the cell's faces; the paper shows bimodal2, aligned, with pressure (58.7%).",
            rep.id,
            rep.blocks.len(),
            100.0 * rep.result.phi_touched
        ),
    }))
}

fn plot(path: &Path, g: &GroupData, rep: &Replica) -> DrawResult<()> {
    style::init();
    let canvas = render(rep, g.first.spec.powder.is_monomodal());
    let area = BitMapBackend::new(path, (W as u32, H as u32 + 60)).into_drawing_area();
    area.fill(&WHITE)?;
    for (i, &on) in canvas.set.iter().enumerate() {
        if on {
            let c = canvas.rgb[i];
            area.draw_pixel(((i % W) as i32, (i / W) as i32), &RGBColor(c[0], c[1], c[2]))?;
        }
    }
    // The nine visible edges of the cell (the three at the far corner are hidden).
    let cam = Camera { side: rep.result.domain };
    let l = rep.result.domain;
    let corner = |m: [u8; 3]| [f64::from(m[0]) * l, f64::from(m[1]) * l, f64::from(m[2]) * l];
    let px = |p: [f64; 3]| {
        let (x, y, _) = cam.project(p);
        (x.round() as i32, y.round() as i32)
    };
    for (a, b) in [
        ([1, 0, 0], [1, 1, 0]),
        ([1, 0, 0], [1, 0, 1]),
        ([0, 1, 0], [1, 1, 0]),
        ([0, 1, 0], [0, 1, 1]),
        ([0, 0, 1], [1, 0, 1]),
        ([0, 0, 1], [0, 1, 1]),
        ([1, 1, 1], [0, 1, 1]),
        ([1, 1, 1], [1, 0, 1]),
        ([1, 1, 1], [1, 1, 0]),
    ] {
        area.draw(&PathElement::new(vec![px(corner(a)), px(corner(b))], BLACK.mix(0.6).stroke_width(1)))?;
    }
    let font = style::font(style::LABEL + 2);
    for (label, at, off) in [("x", [1, 0, 0], (-28, 4)), ("y", [0, 1, 0], (16, 4)), ("z", [0, 0, 1], (-6, -34))] {
        let (x, y) = px(corner(at));
        area.draw(&Text::new(label, (x + off.0, y + off.1), font.clone()))?;
    }
    let title = format!(
        "{}: {} {}, case {}, φ = {:.1}%",
        rep.id,
        g.first.powder,
        g.first.pressure,
        g.first.case,
        100.0 * rep.result.phi_touched
    );
    area.draw(&Text::new(title, (20, 15), style::font(style::TITLE)))?;
    let classes = g.first.spec.powder.classes.len();
    let monomodal = g.first.spec.powder.is_monomodal();
    let mut x = 30;
    for c in 0..if monomodal { 1 } else { classes } {
        area.draw(&Rectangle::new([(x, H as i32 + 10), (x + 28, H as i32 + 38)], class_colour(c).filled()))?;
        let label = class_name(c, ClassNames::of(&g.first.spec.powder, false));
        area.draw(&Text::new(label.clone(), (x + 38, H as i32 + 12), style::font(style::LEGEND + 3)))?;
        x += 60 + 12 * label.len() as i32;
    }
    area.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::wrap_interval;

    /// An aligned block longer than the cell (`sigma2` large: the sweep warns of it, and runs) is split into pieces
    /// inside the cell, as the caption says: its second piece ran past the far face, out of the cube and over the
    /// figure's title.
    #[test]
    fn a_side_longer_than_the_cell_is_cut_at_its_faces() {
        for (lo, len) in [(0.5, 0.3), (0.5, 0.7), (0.5, 2.2), (0.0, 3.0), (0.9, 1.05)] {
            let pieces = wrap_interval(lo, lo + len, 1.0);
            assert!(pieces.iter().all(|&(a, b)| (0.0..=1.0).contains(&a) && a < b && b <= 1.0), "{lo} + {len}: {pieces:?}");
            let total: f64 = pieces.iter().map(|(a, b)| b - a).sum();
            assert!((total - len).abs() < 1e-12, "{lo} + {len}: {pieces:?} cover {total}");
        }
    }
}
