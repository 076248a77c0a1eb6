//! `sweep image REALIZATION_DIR --convention C`: the voxel image (`voxels.npy`,
//! [`packing_core::VoxelImage`]) of a realization that has already run, from its folder's
//! `result.json` (the grid `N`, `L`, `r` and the classes) and `blocks.csv` or `spheres.csv`,
//! whose floats round-trip: the same bytes as `[analysis] voxel_image` writes during the run,
//! without running it again or touching the sweep's state.

use crate::cli::{ImageArgs, VoxelImageArg};
use crate::error::{self, Failure};
use crate::output::write_atomic;
use anyhow::{ensure, Context};
use packing_core::image::MAX_IMAGE_CLASSES;
use packing_core::spheres::{read_spheres, Sphere};
use packing_core::{Convention, VoxelImage};
use std::io::BufReader;
use std::path::Path;

/// Runs `sweep image`.
pub fn main(args: &ImageArgs) -> Result<(), Failure> {
    let conv = match args.convention {
        VoxelImageArg::Touched => Convention::Touched,
        VoxelImageArg::Centre => Convention::Centre,
    };
    let out = args.out.clone().unwrap_or_else(|| args.dir.join("voxels.npy"));
    let folder = out.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if !folder.is_dir() {
        return Err(error::input(anyhow::anyhow!(
            "invalid --out = {}: the folder {} does not exist",
            out.display(),
            folder.display()
        )));
    }
    let image = image_of(&args.dir, conv).map_err(error::input)?;
    write_atomic(&out, |w| Ok(image.write_npy(w)?)).map_err(error::run)?;
    let name = match conv {
        Convention::Touched => "touched",
        Convention::Centre => "centre",
    };
    eprintln!("{}³ voxels, {name} -> {}", image.n, out.display());
    Ok(())
}

/// The image of the realization in `dir`.
fn image_of(dir: &Path, conv: Convention) -> anyhow::Result<VoxelImage> {
    let (result, shape) = crate::layout::read_result(&dir.join("result.json"), crate::plan::NO_CASE)?;
    let classes = result.classes.len();
    ensure!(
        classes <= MAX_IMAGE_CLASSES,
        "{}: {classes} classes, a voxel image labels at most {MAX_IMAGE_CLASSES}",
        dir.join("result.json").display()
    );
    let (n, side) = (result.voxels as usize, result.domain);
    ensure!(
        (2..=4096).contains(&n) && side.is_finite() && side > 0.0 && result.radius.is_finite() && result.radius > 0.0,
        "{}: not a valid grid (voxels {n}, domain {side}, radius {})",
        dir.join("result.json").display(),
        result.radius
    );
    let open = |name: &str| {
        let path = dir.join(name);
        std::fs::File::open(&path)
            .map(BufReader::new)
            .with_context(|| format!("{}: cannot read", path.display()))
            .map(|f| (path, f))
    };
    let out_of_range = |path: &Path, class: u32| {
        anyhow::anyhow!("{}: class {class} is not one of the {classes} classes of result.json", path.display())
    };
    if shape == "blocks" {
        let (path, file) = open("blocks.csv")?;
        let rows = packing_core::io::read_blocks(file).with_context(|| format!("{}: bad block table", path.display()))?;
        if let Some(r) = rows.iter().find(|r| r.class as usize >= classes) {
            return Err(out_of_range(&path, r.class));
        }
        let blocks: Vec<_> = rows.iter().map(|r| r.block()).collect();
        Ok(VoxelImage::of_blocks(&blocks, classes, n, side, result.radius, conv))
    } else {
        let (path, file) = open("spheres.csv")?;
        let rows = read_spheres(file).with_context(|| format!("{}: bad sphere table", path.display()))?;
        if let Some(r) = rows.iter().find(|r| r.class as usize >= classes) {
            return Err(out_of_range(&path, r.class));
        }
        let spheres: Vec<Sphere> =
            rows.iter().map(|r| Sphere { class: r.class, diameter: r.diameter, centre: [r.x, r.y, r.z] }).collect();
        Ok(VoxelImage::of_sphere_list(&spheres, classes, n, side, conv))
    }
}
