//! A cell list of sphere centres with cells at least `D` wide, so a conflict (R6) can only
//! come from the cells that the cube `[p - D, p + D]` overlaps: two or three per axis.

use super::SphereIndex;
use crate::domain::PeriodicBox;

#[derive(Debug, Clone, Copy)]
struct Entry {
    p: [f64; 3],
    block: u32,
}

/// The exact conflict index of both engines (SPEC R7).
#[derive(Debug, Clone)]
pub struct CellGrid {
    domain: PeriodicBox,
    reach: f64,
    cells_per_side: usize,
    inv_width: f64,
    cells: Vec<Vec<Entry>>,
    len: usize,
}

impl CellGrid {
    /// An empty grid for conflict distance `reach = D` (`0 < D < L / 2`).
    pub fn new(domain: PeriodicBox, reach: f64) -> Self {
        let m = ((domain.side() / reach).floor() as usize).clamp(1, 256);
        Self {
            domain,
            reach,
            cells_per_side: m,
            inv_width: m as f64 / domain.side(),
            cells: vec![Vec::new(); m * m * m],
            len: 0,
        }
    }

    /// Number of indexed spheres.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether no sphere is indexed.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    #[inline]
    fn cell_of(&self, x: f64) -> usize {
        ((x * self.inv_width) as usize).min(self.cells_per_side - 1)
    }

    #[inline]
    fn flat(&self, c: [usize; 3]) -> usize {
        (c[2] * self.cells_per_side + c[1]) * self.cells_per_side + c[0]
    }

    /// The cells overlapped along one axis by `[x - D, x + D]`, wrapped, as (first, count).
    #[inline]
    fn span(&self, x: f64) -> (usize, usize) {
        let m = self.cells_per_side as isize;
        let lo = ((x - self.reach) * self.inv_width).floor() as isize;
        let hi = ((x + self.reach) * self.inv_width).floor() as isize;
        let count = ((hi - lo + 1) as usize).min(self.cells_per_side);
        (lo.rem_euclid(m) as usize, count)
    }
}

impl SphereIndex for CellGrid {
    fn insert(&mut self, block: u32, centres: &[[f64; 3]]) {
        for &p in centres {
            let i = self.flat([self.cell_of(p[0]), self.cell_of(p[1]), self.cell_of(p[2])]);
            self.cells[i].push(Entry { p, block });
        }
        self.len += centres.len();
    }

    fn remove(&mut self, block: u32, centres: &[[f64; 3]]) {
        for &p in centres {
            let i = self.flat([self.cell_of(p[0]), self.cell_of(p[1]), self.cell_of(p[2])]);
            let cell = &mut self.cells[i];
            if let Some(k) = cell.iter().position(|e| e.block == block && e.p == p) {
                cell.swap_remove(k);
                self.len -= 1;
            }
        }
    }

    #[inline]
    fn conflicts(&self, p: [f64; 3], ignore: u32) -> bool {
        let m = self.cells_per_side;
        let (x0, nx) = self.span(p[0]);
        let (y0, ny) = self.span(p[1]);
        let (z0, nz) = self.span(p[2]);
        let d = self.reach;
        for dz in 0..nz {
            let cz = (z0 + dz) % m;
            for dy in 0..ny {
                let cy = (y0 + dy) % m;
                for dx in 0..nx {
                    let cx = (x0 + dx) % m;
                    for e in &self.cells[(cz * m + cy) * m + cx] {
                        if e.block != ignore
                            && self.domain.min_image(e.p[0] - p[0]).abs() <= d
                            && self.domain.min_image(e.p[1] - p[1]).abs() <= d
                            && self.domain.min_image(e.p[2] - p[2]).abs() <= d
                        {
                            return true;
                        }
                    }
                }
            }
        }
        false
    }
}
