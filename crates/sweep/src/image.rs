//! `sweep image REALIZATION_DIR --convention C`: the voxel image (`voxels.npy`,
//! [`packing_core::VoxelImage`]) of a realization that has already run, from its folder's
//! `result.json` (the grid `N`, `L`, `r` and the classes) and `blocks.csv` or `spheres.csv`,
//! whose floats round-trip: the same bytes as `[analysis] voxel_image` writes during the run,
//! without running it again or touching the sweep's state.
//!
//! The tables are checked before they are drawn (finite values inside the domain, sizes a
//! block of the domain can have, as many fillers per class as `result.json` counts), and the
//! image after: its labels must count exactly the voxel fractions `result.json` records for
//! the convention (`densities_touched` or `densities_centre`). A table that does not belong
//! to its record, or was damaged, is refused rather than drawn whenever that shows in the
//! counts or the fractions (a block moved by whole voxels along an axis would not show).

use crate::cli::ImageArgs;
use crate::error::{self, Failure};
use crate::output::write_atomic_unless;
use anyhow::{bail, ensure, Context};
use packing_core::image::MAX_IMAGE_CLASSES;
use packing_core::spheres::{read_spheres, Sphere};
use packing_core::{Convention, RunResult, VoxelImage};
use std::io::BufReader;
use std::path::Path;
use std::sync::atomic::Ordering;

/// Runs `sweep image`.
pub fn main(args: &ImageArgs) -> Result<(), Failure> {
    let conv = Convention::from(args.convention);
    if !args.dir.is_dir() {
        return Err(error::input(anyhow::anyhow!("invalid REALIZATION_DIR = {}: not a folder", args.dir.display())));
    }
    let out = args.out.clone().unwrap_or_else(|| args.dir.join("voxels.npy"));
    let folder = out.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let bad_out = |why: String| Err(error::input(anyhow::anyhow!("invalid --out = {}: {why}", out.display())));
    if out.is_dir() {
        return bad_out("it is a folder".into());
    }
    if names_a_folder(&out) {
        return bad_out("it names a folder (give the file's path, e.g. .../voxels.npy)".into());
    }
    if out.exists() && !args.force {
        return bad_out("the file exists (perhaps the image that `run` or `single` wrote); give --force to replace it".into());
    }
    let image = image_of(&args.dir, conv).map_err(error::input)?;
    // (Its folder made with its parents, as `single --out`; checked writable, else exit 2.)
    crate::output::prepare_dir(folder, &out).map_err(error::input)?;
    // From here a Ctrl-C or SIGTERM lets the temporary file be removed rather than left in
    // the folder (N³ bytes; it was, when the signal came while it was written).
    let stop = crate::runner::stop_on_ctrl_c("the image is not written");
    let written = write_atomic_unless(&out, &stop, |w| Ok(image.write_npy(w)?));
    if matches!(written, Ok(false)) || (written.is_err() && stop.load(Ordering::SeqCst)) {
        let earlier = if out.exists() { " (the earlier file is left as it was)" } else { "" };
        return Err(Failure::Interrupted(format!(
            "interrupted: the image was not written to {}{earlier}; run the same command again",
            out.display()
        )));
    }
    written.map_err(error::run)?;
    eprintln!("{}³ voxels, {} -> {}", image.n, conv.name(), out.display());
    Ok(())
}

/// Whether `path` as given names a folder that need not exist yet: it ends in a separator or
/// in `.` or `..` as its last component. `Path::parent` does not show it (`a/b/`'s parent is
/// `a`), so `--out new/sub/` made `new`, wrote the image there and failed to rename it into
/// `new/sub/` ("rename failed: Not a directory", exit 1: the walkthrough's find).
fn names_a_folder(path: &Path) -> bool {
    let text = path.as_os_str().to_string_lossy();
    let last = text.rsplit(std::path::is_separator).next().unwrap_or("");
    text.ends_with(std::path::is_separator) || last == "." || last == ".."
}

/// The image of the realization in `dir`, checked against its `result.json`.
fn image_of(dir: &Path, conv: Convention) -> anyhow::Result<VoxelImage> {
    let record = dir.join("result.json");
    ensure!(
        record.is_file() || !dir.is_dir(),
        "{}: not a realization's folder (no result.json): give one realization's, \
         RESULTS/SWEEP/realizations/ID or a `single --out` folder",
        dir.display()
    );
    let (result, shape) = crate::layout::read_result(&record, crate::plan::NO_CASE)?;
    let classes = result.classes.len();
    ensure!(
        classes <= MAX_IMAGE_CLASSES,
        "{}: {classes} classes, a voxel image labels at most {MAX_IMAGE_CLASSES}",
        record.display()
    );
    let (n, side, r) = (result.voxels as usize, result.domain, result.radius);
    let positive = |x: f64| x.is_finite() && x > 0.0;
    ensure!(
        (2..=4096).contains(&n) && positive(side) && positive(r) && result.counts.len() == classes,
        "{}: not a valid record (voxels {n}, domain {side}, radius {r}, {} counts for {classes} classes)",
        record.display(),
        result.counts.len()
    );
    let open = |name: &str| {
        let path = dir.join(name);
        let file = std::fs::File::open(&path).map(BufReader::new).with_context(|| format!("{}: cannot read", path.display()))?;
        anyhow::Ok((path, file))
    };
    let inside = |x: f64| x.is_finite() && (0.0..side).contains(&x);
    let image = if shape == "blocks" {
        let (path, file) = open("blocks.csv")?;
        let rows = packing_core::io::read_blocks(file).with_context(|| format!("{}: bad block table", path.display()))?;
        // A block's side (n + 1) r is at most L (SPEC R2; the model refuses larger ones).
        let fits = |k: u32| k >= 1 && (f64::from(k) + 1.0) * r <= side * (1.0 + 1e-9);
        for (line, b) in rows.iter().enumerate() {
            let angles = [b.theta_x, b.theta_y, b.theta_z];
            if (b.class as usize) >= classes
                || ![b.x0, b.y0, b.z0].iter().all(|&x| inside(x))
                || !angles.iter().all(|a| a.is_finite())
                || ![b.nx, b.ny, b.nz].iter().all(|&k| fits(k))
            {
                bail!(
                    "{}: row {} is not a block of this realization (class, position in [0, L), angles or sizes)",
                    path.display(),
                    line + 1
                );
            }
        }
        check_counts(&path, rows.iter().map(|b| b.class), &result)?;
        let blocks: Vec<_> = rows.iter().map(|b| b.block()).collect();
        VoxelImage::of_blocks(&blocks, classes, n, side, r, conv).context("voxels.npy")?
    } else {
        let (path, file) = open("spheres.csv")?;
        let rows = read_spheres(file).with_context(|| format!("{}: bad sphere table", path.display()))?;
        for (line, s) in rows.iter().enumerate() {
            if (s.class as usize) >= classes
                || ![s.x, s.y, s.z].iter().all(|&x| inside(x))
                || !(positive(s.diameter) && s.diameter <= side)
            {
                bail!(
                    "{}: row {} is not a sphere of this realization (class, centre in [0, L) or diameter)",
                    path.display(),
                    line + 1
                );
            }
        }
        check_counts(&path, rows.iter().map(|s| s.class), &result)?;
        let spheres: Vec<Sphere> =
            rows.iter().map(|s| Sphere { class: s.class, diameter: s.diameter, centre: [s.x, s.y, s.z] }).collect();
        VoxelImage::of_sphere_list(&spheres, classes, n, side, conv).context("voxels.npy")?
    };
    let recorded = match conv {
        Convention::Touched => &result.densities_touched,
        Convention::Centre => &result.densities_centre,
    };
    let total = (n as f64).powi(3);
    let counts = image.counts(classes);
    ensure!(
        recorded.len() == classes && counts[1..].iter().zip(recorded).all(|(&c, &d)| c as f64 / total == d),
        "{}: the image's voxel fractions {:?} are not the ones the record holds, {recorded:?}: the tables do not belong to it",
        record.display(),
        counts[1..].iter().map(|&c| c as f64 / total).collect::<Vec<_>>()
    );
    Ok(image)
}

/// Checks that the table at `path` has as many fillers of each class as `result` counts.
fn check_counts(path: &Path, classes: impl Iterator<Item = u32>, result: &RunResult) -> anyhow::Result<()> {
    let mut counts = vec![0usize; result.counts.len()];
    for c in classes {
        counts[c as usize] += 1;
    }
    ensure!(counts == result.counts, "{}: {counts:?} per class, result.json counts {:?}", path.display(), result.counts);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::names_a_folder;
    use std::path::Path;

    /// A path ending in a separator, `.` or `..` names a folder; a file's path does not.
    #[test]
    fn paths_that_name_a_folder() {
        for folder in ["new/sub/", "new/sub//", "/", ".", "..", "a/.", "a/..", "./"] {
            assert!(names_a_folder(Path::new(folder)), "{folder}");
        }
        for file in ["voxels.npy", "a/voxels.npy", "./v.npy", "a/.v.npy", "a/v..", "../v"] {
            assert!(!names_a_folder(Path::new(file)), "{file}");
        }
    }
}
