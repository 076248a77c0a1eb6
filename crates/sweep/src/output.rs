//! Atomic file output: write to a temporary file in the target's folder, fsync, rename.
//! A process killed at any point leaves either the old file or the complete new one.

use crate::analyses::{AnalysisOutputs, FILES};
use anyhow::Context;
use packing_core::analysis::{export, Correlation, OrientationStats, PairFunctions, Rdf};
use packing_core::rsa::Packing;
use packing_core::spheres::{SphereFractions, SpherePacking, SphereResult};
use packing_core::VoxelImage;
use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Writes `path` atomically with what `fill` writes.
pub fn write_atomic(path: &Path, fill: impl FnOnce(&mut dyn Write) -> anyhow::Result<()>) -> anyhow::Result<()> {
    write_atomic_unless(path, &NOT_STOPPED, fill).map(|_| ())
}

/// A flag never set: [`write_atomic`]'s, which always finishes.
static NOT_STOPPED: AtomicBool = AtomicBool::new(false);

/// [`write_atomic`], unless `stop` is set by the time the file is written and synced: then
/// the temporary file is removed, `path` is left as it was, and the answer is `false` (a
/// Ctrl-C while a large file is written leaves neither it nor a temporary file).
pub fn write_atomic_unless(
    path: &Path,
    stop: &AtomicBool,
    fill: impl FnOnce(&mut dyn Write) -> anyhow::Result<()>,
) -> anyhow::Result<bool> {
    replace_atomically_unless(path, "", stop, |tmp| {
        let mut buf = std::io::BufWriter::new(tmp.as_file_mut());
        fill(&mut buf).with_context(|| format!("{}: write failed", path.display()))?;
        buf.flush().with_context(|| format!("{}: write failed", path.display()))
    })
}

/// Replaces `path` atomically: `write` fills a new temporary file `.tmp-…{suffix}` in the
/// folder of `path` (through its handle, or by its path as a plotting backend does), which is
/// then synced and renamed to `path`. Errors name `path`, or the folder for the temporary file.
pub fn replace_atomically(
    path: &Path,
    suffix: &str,
    write: impl FnOnce(&mut tempfile::NamedTempFile) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    replace_atomically_unless(path, suffix, &NOT_STOPPED, write).map(|_| ())
}

/// [`replace_atomically`], unless `stop` is set once the temporary file is synced (looked at
/// last, just before the rename): then it is removed and the answer is `false`.
fn replace_atomically_unless(
    path: &Path,
    suffix: &str,
    stop: &AtomicBool,
    write: impl FnOnce(&mut tempfile::NamedTempFile) -> anyhow::Result<()>,
) -> anyhow::Result<bool> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let mut builder = tempfile::Builder::new();
    builder.prefix(".tmp-").suffix(suffix);
    // Results are for reading by others: rw-r--r-- (less the umask), not a temporary
    // file's private 0600.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o644));
    }
    let mut tmp = builder.tempfile_in(dir).with_context(|| format!("{}: cannot create a temporary file", dir.display()))?;
    write(&mut tmp)?;
    // (Written through this handle, or through one of the writer's own: the same file.)
    tmp.as_file().sync_all().with_context(|| format!("{}: fsync failed", path.display()))?;
    if stop.load(Ordering::SeqCst) {
        return Ok(false);
    }
    tmp.persist(path).map_err(|e| e.error).with_context(|| format!("{}: rename failed", path.display()))?;
    Ok(true)
}

/// Makes sure `dir` exists (creating it and its parents, as `mkdir -p`) and is writable. On
/// failure the folders it created are removed again, so that bad input leaves nothing behind.
/// Errors name `out`, the `--out` as given (`dir` itself, or the file to be written in it).
pub fn prepare_dir(dir: &Path, out: &Path) -> anyhow::Result<()> {
    // The folders to create, deepest first.
    let missing: Vec<&Path> = dir.ancestors().take_while(|a| !a.as_os_str().is_empty() && !a.exists()).collect();
    // The deepest existing ancestor must be a folder (`create_dir_all` would say "File exists").
    if let Some(file) = dir.ancestors().find(|a| a.exists()).filter(|a| !a.is_dir()) {
        anyhow::bail!("invalid --out = {}: {} is a file, not a folder", out.display(), file.display());
    }
    let folder = if dir == out { String::from("the folder") } else { format!("its folder {}", dir.display()) };
    let prepared = std::fs::create_dir_all(dir)
        .with_context(|| format!("invalid --out = {}: cannot create {folder}", out.display()))
        .and_then(|()| {
            tempfile::tempfile_in(dir).with_context(|| format!("invalid --out = {}: {folder} is not writable", out.display()))
        });
    if prepared.is_err() {
        for created in missing {
            // (Only empty folders go; one that is not is left.)
            let _ = std::fs::remove_dir(created);
        }
    }
    prepared.map(drop)
}

/// Checks that `dir` (an existing folder, `what` it is for the message) takes new files,
/// before a command writes its outputs there: an unwritable folder is bad input (exit 2).
pub fn check_writable(dir: &Path, what: &str) -> anyhow::Result<()> {
    tempfile::tempfile_in(dir)
        .map(drop)
        .with_context(|| format!("invalid {what} = {}: the folder is not writable", dir.display()))
}

/// Writes a small value as pretty JSON, atomically, with a final newline.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> anyhow::Result<()> {
    write_atomic(path, |w| {
        serde_json::to_writer_pretty(&mut *w, value)?;
        writeln!(w)?;
        Ok(())
    })
}

/// What [`write_realization`] wrote.
pub struct Written {
    /// The result record.
    pub result: packing_core::RunResult,
    /// Wall-clock seconds of the analyses (computing and writing them).
    pub analysis_s: f64,
}

/// Writes a finished realization into `dir` (the output contract of `sweep single`, shared by
/// `sweep run`), each file atomically: `blocks.csv`, the analysis files `outputs` asks for
/// ([`crate::analyses`]), then `result.json`. An analysis file switched off is removed if an
/// earlier run left one, so the folder always shows the current settings. An earlier
/// `result.json` is removed first, so that a folder with a `result.json` holds one whole
/// realization, and one without it an unfinished one.
///
/// `None` when `stop` is set before `result.json` is written (a Ctrl-C; looked at inside the
/// pass over the pairs, which it ends, and last before `result.json`): the folder is then
/// unfinished (`single` then removes its files, [`discard`]; `run` leaves them, as another
/// process may be writing the same realization, and without `done.json` it is pending).
pub fn write_realization(
    dir: &Path,
    packing: &Packing,
    outputs: &AnalysisOutputs,
    stop: &AtomicBool,
) -> anyhow::Result<Option<Written>> {
    remove_if_there(&dir.join("result.json"), "the result of an earlier run")?;
    let fractions = packing_core::Fractions::of(packing);
    let result = packing_core::RunResult::new(packing, &fractions);
    write_atomic(&dir.join("blocks.csv"), |w| Ok(packing_core::io::write_blocks(packing, w)?))?;
    let start = Instant::now();
    let p = &outputs.params;
    let shells = p.shells(packing.domain().side());
    // R13 and R15 from one pass over the pairs when both are asked for; `None`: stopped.
    let pair_functions = || -> Option<(Option<Rdf>, Option<Correlation>)> {
        if outputs.rdf && outputs.correlation {
            let f = PairFunctions::of_in_until(packing, shells, p.lorentz_width, p.correlation_class, stop)?;
            return Some((Some(f.rdf), Some(f.correlation)));
        }
        let rdf = if outputs.rdf { Some(Rdf::of_in_until(packing, shells, stop)?) } else { None };
        let corr = if outputs.correlation {
            Some(Correlation::of_in_until(packing, shells, p.lorentz_width, p.correlation_class, stop)?)
        } else {
            None
        };
        Some((rdf, corr))
    };
    let Some((rdf, corr)) = pair_functions() else { return Ok(None) };
    if let Some(rdf) = &rdf {
        write_atomic(&dir.join("rdf.csv"), |w| Ok(export::write_rdf(rdf, w)?))?;
    }
    if let Some(c) = &corr {
        write_atomic(&dir.join("correlation.csv"), |w| Ok(export::write_correlation(c, w)?))?;
    }
    if outputs.orientation {
        let stats = OrientationStats::of(packing);
        write_atomic(&dir.join("orientation.csv"), |w| Ok(export::write_orientation(stats.as_ref(), corr.as_ref(), w)?))?;
    }
    if outputs.kinetics {
        write_atomic(&dir.join("kinetics.csv"), |w| Ok(export::write_kinetics(&packing.kinetics.points, w)?))?;
    }
    if let Some(conv) = outputs.voxel_image {
        write_voxel_image(dir, &VoxelImage::of_packing(packing, conv).context("voxels.npy")?)?;
    }
    let Some(analysis_s) = finish(dir, outputs, ("spheres.csv", "a sphere table"), start, stop, &result)? else {
        return Ok(None);
    };
    Ok(Some(Written { result, analysis_s }))
}

/// The end of both writers: removes the analysis files `outputs` does not write and the other
/// shape's table (`other`: its file and what it is), then, unless `stop` is set (the last look
/// before it), writes `record` as `result.json`. Returns the seconds since `start`, the
/// analyses' time, or `None` when stopped.
fn finish<T: serde::Serialize>(
    dir: &Path,
    outputs: &AnalysisOutputs,
    other: (&str, &str),
    start: Instant,
    stop: &AtomicBool,
    record: &T,
) -> anyhow::Result<Option<f64>> {
    remove_switched_off(dir, outputs)?;
    remove_if_there(&dir.join(other.0), &format!("{} of an earlier run", other.1))?;
    let analysis_s = start.elapsed().as_secs_f64();
    if stop.load(Ordering::SeqCst) {
        return Ok(None);
    }
    write_json(&dir.join("result.json"), record)?;
    Ok(Some(analysis_s))
}

/// Removes the realization files from `dir` (the tables, [`FILES`] and `result.json`; other
/// files stay): `single` stopped after its generation leaves neither its own partial files
/// nor an earlier run's beside them.
pub fn discard(dir: &Path) -> anyhow::Result<()> {
    for file in ["result.json", "blocks.csv", "spheres.csv"].iter().chain(&FILES) {
        remove_if_there(&dir.join(file), "a file of the interrupted realization")?;
    }
    Ok(())
}

/// Writes `voxels.npy`.
fn write_voxel_image(dir: &Path, image: &VoxelImage) -> anyhow::Result<()> {
    write_atomic(&dir.join("voxels.npy"), |w| Ok(image.write_npy(w)?))
}

/// Removes the analysis files `outputs` does not write.
fn remove_switched_off(dir: &Path, outputs: &AnalysisOutputs) -> anyhow::Result<()> {
    for file in FILES.iter().filter(|f| !outputs.writes(f)) {
        remove_if_there(&dir.join(file), "the switched-off analysis file")?;
    }
    Ok(())
}

/// Removes `path` if it exists (`what` it is, for the message).
pub fn remove_if_there(path: &Path, what: &str) -> anyhow::Result<()> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            Err(e).with_context(|| format!("{}: cannot remove {what}", path.display()))
        }
        _ => Ok(()),
    }
}

/// Writes a finished sphere realization (SPEC R17) into `dir`, each file atomically:
/// `spheres.csv`, `rdf.csv` (R13 of the sphere centres, by class) and `kinetics.csv` when
/// `outputs` asks for them, then `result.json` (a [`SphereResult`]). The returned record is
/// the sphere record read as a block one ([`crate::layout::as_run_result`]). As
/// [`write_realization`]: an earlier `result.json` is removed first, and `None` means stopped
/// before `result.json` was written.
pub fn write_sphere_realization(
    dir: &Path,
    packing: &SpherePacking,
    outputs: &AnalysisOutputs,
    stop: &AtomicBool,
) -> anyhow::Result<Option<Written>> {
    remove_if_there(&dir.join("result.json"), "the result of an earlier run")?;
    let fractions = SphereFractions::of(packing);
    let record = SphereResult::new(packing, &fractions);
    write_atomic(&dir.join("spheres.csv"), |w| Ok(packing_core::spheres::write_spheres(packing, w)?))?;
    let start = Instant::now();
    if outputs.rdf {
        let centres: Vec<[f64; 3]> = packing.spheres.iter().map(|s| s.centre).collect();
        let classes: Vec<u32> = packing.spheres.iter().map(|s| s.class).collect();
        let shells = outputs.params.shells(packing.domain().side());
        let Some(rdf) = Rdf::compute_in_until(&centres, &classes, &packing.domain(), shells, stop) else {
            return Ok(None);
        };
        // Every class of the powder, spheres or none (the columns follow the powder).
        let rdf = rdf.with_types(packing.spec.powder.classes.len());
        write_atomic(&dir.join("rdf.csv"), |w| Ok(export::write_rdf(&rdf, w)?))?;
    }
    if outputs.kinetics {
        write_atomic(&dir.join("kinetics.csv"), |w| Ok(export::write_kinetics(&packing.kinetics.points, w)?))?;
    }
    if let Some(conv) = outputs.voxel_image {
        write_voxel_image(dir, &VoxelImage::of_spheres(packing, conv).context("voxels.npy")?)?;
    }
    let Some(analysis_s) = finish(dir, outputs, ("blocks.csv", "a block table"), start, stop, &record)? else {
        return Ok(None);
    };
    let (result, _) = crate::layout::as_run_result(serde_json::to_value(&record)?, crate::plan::NO_CASE)?;
    Ok(Some(Written { result, analysis_s }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analyses::AnalysisSettings;
    use packing_core::spheres::{run_spheres, DiameterRule, SphereSpec};
    use packing_core::{run, Case, ModelParams, Powder, RunSpec, Silent};

    /// `prepare_dir` makes nested folders (and accepts them again); when it fails it leaves
    /// what was there and no folder of its own.
    #[cfg(unix)]
    #[test]
    fn prepare_dir_makes_parents_and_leaves_nothing_behind_on_failure() {
        use std::os::unix::fs::PermissionsExt;
        let tmp = tempfile::tempdir().unwrap();
        let ok = tmp.path().join("a/b/c");
        prepare_dir(&ok, &ok).unwrap();
        prepare_dir(&ok, &ok).unwrap();
        assert!(ok.is_dir());
        // Folders made, then one whose name is too long for the file system: the made ones go.
        let long = tmp.path().join("n/m").join("x".repeat(300));
        assert!(prepare_dir(&long, &long).is_err());
        assert!(!tmp.path().join("n").exists(), "the folders made for it are removed");
        // A file where a folder must go.
        std::fs::write(tmp.path().join("f"), b"x").unwrap();
        let below = tmp.path().join("f/g/h");
        let err = prepare_dir(&below, &below.join("v.npy")).unwrap_err().to_string();
        assert_eq!(
            err,
            format!(
                "invalid --out = {}: {} is a file, not a folder",
                below.join("v.npy").display(),
                tmp.path().join("f").display()
            )
        );
        assert_eq!(std::fs::read(tmp.path().join("f")).unwrap(), b"x");
        // Inside a read-only folder (skipped as root, who may write there anyway; the test of
        // unwritable folders in tests/run.rs runs `single --out` there as `nobody`).
        let ro = tmp.path().join("ro");
        std::fs::create_dir(&ro).unwrap();
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
        if std::fs::create_dir(ro.join("probe")).is_err() {
            assert!(prepare_dir(&ro.join("p/q"), &ro.join("p/q")).is_err());
            assert_eq!(std::fs::read_dir(&ro).unwrap().count(), 0);
        }
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o755)).unwrap();
    }

    /// A write that fails halfway leaves the earlier file as it was and no temporary file; one
    /// that succeeds replaces it whole, readable by others (0644 less the umask).
    #[test]
    fn a_failed_write_leaves_the_earlier_file() {
        let tmp = tempfile::tempdir().unwrap();
        let path = tmp.path().join("summary.csv");
        std::fs::write(&path, b"earlier\n").unwrap();
        let failed = write_atomic(&path, |w| {
            w.write_all(&[b'x'; 100_000])?;
            anyhow::bail!("disk full")
        });
        assert!(failed.is_err());
        assert_eq!(std::fs::read(&path).unwrap(), b"earlier\n");
        assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), 1, "no temporary file is left");
        write_atomic(&path, |w| Ok(w.write_all(b"new\n")?)).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"new\n");
        assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), 1);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            // (As readable as a file the umask lets `std::fs::write` make: 0666 less it.)
            let plain = tmp.path().join("plain");
            std::fs::write(&plain, b"").unwrap();
            let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o444;
            assert_eq!(mode(&path), mode(&plain), "readable as a plain file");
        }
    }

    /// A stop flag set before the result is written leaves the folder without `result.json`,
    /// also when no analysis is asked for (no pass over the pairs that could stop), and ends
    /// the pass over the pairs before `rdf.csv`; unset, the same call writes both. Blocks and
    /// spheres. Stopped, then [`discard`]ed, the folder keeps no realization file, neither
    /// this run's nor an earlier run's, and keeps the others.
    #[test]
    fn a_set_stop_flag_leaves_no_result() {
        let params = ModelParams { fail_limit: 300, ..ModelParams::default() };
        let powder = Powder::builtin("bimodal1").unwrap();
        let blocks =
            run(&RunSpec { params: params.clone(), powder: powder.clone(), case: Case::builtin("I").unwrap() }, 1, &mut Silent)
                .unwrap();
        let sphere_spec = SphereSpec { params, powder: powder.clone(), fail_limit: 300, diameter: DiameterRule::Floor };
        let spheres = run_spheres(&sphere_spec, 1, &mut Silent).unwrap();
        let none = AnalysisSettings { rdf: false, correlation: false, orientation: false, kinetics: false, ..Default::default() };
        for settings in [none, AnalysisSettings::default()] {
            for set in [true, false] {
                // An earlier run's files (one of each kind) and a user's.
                let earlier = || {
                    let tmp = tempfile::tempdir().unwrap();
                    for f in ["result.json", "blocks.csv", "spheres.csv", "kinetics.csv", "voxels.npy", "notes.txt"] {
                        std::fs::write(tmp.path().join(f), b"earlier").unwrap();
                    }
                    tmp
                };
                let left = |dir: &Path| {
                    let mut names: Vec<String> =
                        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
                    names.sort();
                    names
                };
                let stop = AtomicBool::new(set);
                let tmp = earlier();
                let written = write_realization(tmp.path(), &blocks, &settings.resolve(&powder), &stop).unwrap();
                assert_eq!(written.is_some(), !set);
                assert_eq!(tmp.path().join("result.json").exists(), !set);
                assert_eq!(tmp.path().join("rdf.csv").exists(), settings.rdf && !set);
                if set {
                    // (What `single` does then.)
                    discard(tmp.path()).unwrap();
                    assert_eq!(left(tmp.path()), ["notes.txt"]);
                }
                let tmp = earlier();
                let written = write_sphere_realization(tmp.path(), &spheres, &settings.resolve_spheres(), &stop).unwrap();
                assert_eq!(written.is_some(), !set);
                assert_eq!(tmp.path().join("result.json").exists(), !set);
                assert_eq!(tmp.path().join("rdf.csv").exists(), settings.rdf && !set);
                if set {
                    // (What `single` does then.)
                    discard(tmp.path()).unwrap();
                    assert_eq!(left(tmp.path()), ["notes.txt"]);
                }
            }
        }
    }
}
