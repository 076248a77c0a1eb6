//! Legends drawn outside the plots, wrapped to the figure's width: each entry a sample (a
//! swatch, a line) and its label, the labels measured in the embedded font. Two layouts:
//! [`Geometry::rows`], entries in order in balanced, centred rows (Figs. 4, 8, 9), and
//! [`Geometry::columns`], a grid of equal columns, or [`Geometry::table`], the same grid with
//! each entry in the column its place in a group names (Fig. 7, whose entries are long and
//! alike: a row per powder, a column per pressure).
//! Positions are pixels from the legend area's left edge; rows count from 0.

use super::style;
use plotters::style::FontDesc;

/// The sizes (px) of a legend: the sample's width, from sample to label, between entries of a
/// row, from one row to the next, and the margin kept clear at each side of the figure.
#[derive(Clone, Copy, Debug)]
pub struct Geometry {
    pub sample: i32,
    pub sample_gap: i32,
    pub entry_gap: i32,
    pub row: i32,
    pub side: i32,
}

/// Where each entry of a legend goes: its left edge and row, and the number of rows.
#[derive(Debug)]
pub struct Layout {
    pub at: Vec<(i32, usize)>,
    pub rows: usize,
}

impl Layout {
    /// The height (px) of the rows after the first, `(rows − 1)` rows of `geometry`: what a
    /// figure adds to its one-row height.
    pub fn extra_height(&self, geometry: &Geometry) -> u32 {
        (self.rows.saturating_sub(1) as i32 * geometry.row) as u32
    }
}

impl Geometry {
    /// The width (px) of an entry whose label is `label_width` wide: sample, gap, label.
    pub fn entry_width(&self, label_width: u32) -> i32 {
        self.sample + self.sample_gap + label_width as i32
    }

    /// Lays the entries out in rows across a figure `width` px wide: entries in order, as few
    /// rows as fit between the margins, each row centred. The rows are balanced: they break as
    /// they would in the narrowest width that needs no more rows and puts no more entries in a
    /// row than in the one above (six alike entries go 3 + 3, not 5 + 1; three go 2 + 1, not
    /// 1 + 2). An entry wider than the figure alone starts at the margin.
    pub fn rows(&self, label_widths: &[u32], width: u32) -> Layout {
        let room = width as i32 - 2 * self.side;
        let mut rows = self.break_rows(label_widths, room);
        // A narrower width never needs fewer rows; a pixel at a time, down to where it needs more.
        if rows.len() > 1 {
            for narrower in (0..room).rev() {
                let candidate = self.break_rows(label_widths, narrower);
                if candidate.len() > rows.len() {
                    break;
                }
                if candidate.windows(2).all(|pair| pair[0].len() >= pair[1].len()) {
                    rows = candidate;
                }
            }
        }
        let mut at = vec![(0, 0); label_widths.len()];
        for (r, row) in rows.iter().enumerate() {
            let total: i32 =
                row.iter().map(|&k| self.entry_width(label_widths[k])).sum::<i32>() + self.entry_gap * (row.len() as i32 - 1);
            let mut x = self.side + ((room - total) / 2).max(0);
            for &k in row {
                at[k] = (x, r);
                x += self.entry_width(label_widths[k]) + self.entry_gap;
            }
        }
        Layout { at, rows: rows.len() }
    }

    /// Lays the entries out in a grid across a figure `width` px wide: as many columns as fit
    /// between the margins, each as wide as the widest entry, filled row by row, the grid
    /// centred (one column at the margin when even that is wider than the figure).
    pub fn columns(&self, label_widths: &[u32], width: u32) -> Layout {
        let cells: Vec<(usize, usize)> = (0..label_widths.len()).map(|k| (0, k)).collect();
        self.table(label_widths, &cells, label_widths.len(), width)
    }

    /// Lays the entries out in a grid as [`Geometry::columns`] does, each in the cell its
    /// `(group, member)` names: every group starts a row, its `member`-th entry in column
    /// `member` (of `members` a group can have), so that the same member is in the same column
    /// in every group; a group whose members do not fit one row takes as many rows as they need,
    /// the columns then holding `member` modulo the columns that fit. A missing member leaves its
    /// cell empty. (Fig. 7: a group is a powder, a member a pressure.)
    pub fn table(&self, label_widths: &[u32], cells: &[(usize, usize)], members: usize, width: u32) -> Layout {
        let room = width as i32 - 2 * self.side;
        let column = label_widths.iter().map(|&w| self.entry_width(w)).max().unwrap_or(0);
        let most = members.max(1) as i32;
        let columns = ((room + self.entry_gap) / (column + self.entry_gap)).clamp(1, most) as usize;
        let total = column * columns as i32 + self.entry_gap * (columns as i32 - 1);
        let left = self.side + ((room - total) / 2).max(0);
        let rows_per_group = members.div_ceil(columns).max(1);
        let at: Vec<(i32, usize)> = cells
            .iter()
            .map(|&(g, m)| (left + (m % columns) as i32 * (column + self.entry_gap), g * rows_per_group + m / columns))
            .collect();
        let rows = at.iter().map(|&(_, r)| r + 1).max().unwrap_or(1);
        Layout { at, rows }
    }

    /// The entries (indices) of each row when rows are `room` px wide: in order, a new row
    /// whenever the next entry would pass the right (an entry wider than `room` has a row).
    fn break_rows(&self, label_widths: &[u32], room: i32) -> Vec<Vec<usize>> {
        let mut rows: Vec<Vec<usize>> = vec![Vec::new()];
        let mut used = 0;
        for (k, &w) in label_widths.iter().enumerate() {
            let row = rows.last_mut().expect("a row");
            let need = self.entry_width(w) + if row.is_empty() { 0 } else { self.entry_gap };
            if !row.is_empty() && used + need > room {
                rows.push(vec![k]);
                used = self.entry_width(w);
            } else {
                row.push(k);
                used += need;
            }
        }
        rows
    }
}

/// The widths (px) of the labels in `font` (a generous guess where the font does not measure).
pub fn label_widths(labels: &[String], font: &FontDesc) -> Vec<u32> {
    style::init();
    labels.iter().map(|l| font.box_size(l).map_or(12 * l.chars().count() as u32, |(w, _)| w)).collect()
}

/// Checks used by the figures' tests: every entry of `layout` lies inside a figure `width` px
/// wide, clear of the margins, and clear of the entry before it in its row; `what` names the
/// case in the message.
#[cfg(test)]
pub fn assert_fits(geometry: &Geometry, layout: &Layout, label_widths: &[u32], width: u32, what: &str) {
    assert_eq!(layout.at.len(), label_widths.len(), "{what}");
    assert_eq!(layout.rows, layout.at.iter().map(|&(_, r)| r + 1).max().unwrap_or(1), "{what}: {layout:?}");
    for (k, (&(x, row), &w)) in layout.at.iter().zip(label_widths).enumerate() {
        let right = x + geometry.entry_width(w);
        assert!(x >= geometry.side && right <= width as i32 - geometry.side, "{what}: entry {k} outside: {layout:?}");
        if k > 0 && layout.at[k - 1].1 == row {
            assert!(layout.at[k - 1].0 + geometry.entry_width(label_widths[k - 1]) < x, "{what}: entry {k} overlaps: {layout:?}");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{assert_fits, Geometry};

    const G: Geometry = Geometry { sample: 26, sample_gap: 8, entry_gap: 34, row: 28, side: 20 };

    /// Both layouts keep every entry inside the figure for 1 to 12 entries of 40 to 300 px, at
    /// the figures' widths; the rows are one when the entries fit in one.
    #[test]
    fn entries_stay_inside_the_figure() {
        for n in 1..=12u32 {
            let widths: Vec<u32> = (0..n).map(|k| 40 + (k * 97) % 261).collect();
            for width in [460, 680, 1000, 1360, 1840] {
                for (name, layout) in [("rows", G.rows(&widths, width)), ("columns", G.columns(&widths, width))] {
                    assert_fits(&G, &layout, &widths, width, &format!("{name}, {n} entries, {width} px"));
                }
                let one_row: i32 = widths.iter().map(|&w| G.entry_width(w) + G.entry_gap).sum::<i32>() - G.entry_gap;
                if one_row <= width as i32 - 2 * G.side {
                    assert_eq!(G.rows(&widths, width).rows, 1, "{n} entries, {width} px");
                }
            }
        }
    }

    /// Rows are centred and balanced; the figure grows by a row's height for each row after the
    /// first.
    #[test]
    fn rows_are_centred_and_balanced() {
        let rows = G.rows(&[100, 100, 100], 1000);
        let total = 3 * G.entry_width(100) + 2 * G.entry_gap;
        assert_eq!(rows.at[0], ((1000 - total) / 2, 0));
        let wrapped = G.rows(&[300, 300, 300, 300], 1000);
        assert_eq!(wrapped.at.iter().map(|a| a.1).collect::<Vec<_>>(), [0, 0, 1, 1]);
        assert_eq!(wrapped.at[0].0, wrapped.at[2].0);
        assert_eq!(wrapped.extra_height(&G), G.row as u32);
        // Two of three fit a row: 2 + 1, though 1 + 2 would be narrower.
        assert_eq!(G.rows(&[200, 200, 120], 640).at.iter().map(|a| a.1).collect::<Vec<_>>(), [0, 0, 1]);
        // Six entries of which five fit a row: 3 + 3; seven: 4 + 3.
        let rows_of = |n: usize| G.rows(&vec![120; n], 5 * 154 + 4 * 34 + 2 * 20).at.iter().map(|a| a.1).collect::<Vec<_>>();
        assert_eq!(rows_of(5), [0; 5]);
        assert_eq!(rows_of(6), [0, 0, 0, 1, 1, 1]);
        assert_eq!(rows_of(7), [0, 0, 0, 0, 1, 1, 1]);
        assert_eq!(rows_of(11), [0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2]);
    }

    /// Columns start at the same x in every row, as far apart as the widest entry needs.
    #[test]
    fn columns_are_aligned() {
        let grid = G.columns(&[300, 200, 250, 100, 300], 1000);
        assert_eq!(grid.rows, 3);
        assert_eq!(grid.at.iter().map(|a| a.1).collect::<Vec<_>>(), [0, 0, 1, 1, 2]);
        assert!(grid.at.iter().step_by(2).all(|&(x, _)| x == grid.at[0].0), "{grid:?}");
        assert_eq!(grid.at[3].0, grid.at[1].0);
        assert_eq!(grid.at[1].0 - grid.at[0].0, G.entry_width(300) + G.entry_gap);
        // Centred: as much room at the left as at the right.
        let right = 1000 - (grid.at[1].0 + G.entry_width(300));
        assert!((grid.at[0].0 - right).abs() <= 1, "{grid:?}");
        // An entry wider than the figure: one column, at the margin.
        assert_eq!(G.columns(&[2000, 10], 1000).at, [(G.side, 0), (G.side, 1)]);
    }

    /// A table puts the same member of every group in the same column, each group from a row
    /// of its own: three members of which two fit a row take two rows per group (a plain grid
    /// put the first group's third member under its first and the second group's first under
    /// its second). All members in a row are as a grid of as many entries would place them.
    #[test]
    fn tables_align_members_in_columns() {
        let cells: Vec<(usize, usize)> = (0..3).flat_map(|g| (0..3).map(move |m| (g, m))).collect();
        let widths = vec![300; cells.len()];
        let table = G.table(&widths, &cells, 3, 1000);
        assert_fits(&G, &table, &widths, 1000, "3 × 3 in 2 columns");
        assert_eq!(table.at.iter().map(|a| a.1).collect::<Vec<_>>(), [0, 0, 1, 2, 2, 3, 4, 4, 5]);
        let x = |k: usize| table.at[k].0;
        assert!((0..9).all(|k| x(k) == x(k % 3 % 2)), "{table:?}");
        assert_ne!(x(0), x(1));
        assert_eq!(table.rows, 6);
        // Three fit a row: a group a row, member m in column m, a missing member a gap.
        let some = [(0, 0), (0, 1), (0, 2), (1, 0), (1, 2)];
        let wide = G.table(&[100; 5], &some, 3, 1000);
        assert_fits(&G, &wide, &[100; 5], 1000, "3 in a row");
        assert_eq!(wide.at.iter().map(|a| a.1).collect::<Vec<_>>(), [0, 0, 0, 1, 1]);
        assert_eq!((wide.at[3].0, wide.at[4].0), (wide.at[0].0, wide.at[2].0));
        assert_eq!(wide.at[..3], G.columns(&[100; 3], 1000).at[..]);
        // Two members that fit a row: as the plain grid of the same entries.
        let pairs: Vec<(usize, usize)> = (0..4).map(|k| (k / 2, k % 2)).collect();
        assert_eq!(G.table(&[300; 4], &pairs, 2, 1000).at, G.columns(&[300; 4], 1000).at);
    }
}
