//! Atomic file output: write to a temporary file in the target's folder, fsync, rename.
//! A process killed at any point leaves either the old file or the complete new one.

use anyhow::Context;
use std::io::Write;
use std::path::Path;

/// Writes `path` atomically with what `fill` writes.
pub fn write_atomic(path: &Path, fill: impl FnOnce(&mut dyn Write) -> anyhow::Result<()>) -> anyhow::Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let mut tmp = tempfile::Builder::new()
        .prefix(".tmp-")
        .tempfile_in(dir)
        .with_context(|| format!("{}: cannot create a temporary file", dir.display()))?;
    {
        let mut buf = std::io::BufWriter::new(tmp.as_file_mut());
        fill(&mut buf).with_context(|| format!("{}: write failed", path.display()))?;
        buf.flush().with_context(|| format!("{}: write failed", path.display()))?;
    }
    tmp.as_file().sync_all().with_context(|| format!("{}: fsync failed", path.display()))?;
    tmp.persist(path).with_context(|| format!("{}: rename failed", path.display()))?;
    Ok(())
}

/// Makes sure `dir` exists (creating it when its parent exists) and is writable.
pub fn prepare_dir(dir: &Path) -> anyhow::Result<()> {
    if !dir.is_dir() {
        let parent = dir.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
        anyhow::ensure!(
            parent.is_dir(),
            "invalid --out = {}: the folder does not exist and neither does its parent",
            dir.display()
        );
        std::fs::create_dir(dir).with_context(|| format!("invalid --out = {}: cannot create the folder", dir.display()))?;
    }
    tempfile::tempfile_in(dir).with_context(|| format!("invalid --out = {}: the folder is not writable", dir.display()))?;
    Ok(())
}

/// Writes a small value as pretty JSON, atomically, with a final newline.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> anyhow::Result<()> {
    write_atomic(path, |w| {
        serde_json::to_writer_pretty(&mut *w, value)?;
        writeln!(w)?;
        Ok(())
    })
}

/// Writes a finished realization's `blocks.csv` and `result.json` into `dir` (the output
/// contract of `sweep single`, shared by `sweep run`), each atomically, and returns the record.
pub fn write_realization(dir: &Path, packing: &packing_core::rsa::Packing) -> anyhow::Result<packing_core::RunResult> {
    let fractions = packing_core::Fractions::of(packing);
    let result = packing_core::RunResult::new(packing, &fractions);
    write_atomic(&dir.join("blocks.csv"), |w| Ok(packing_core::io::write_blocks(packing, w)?))?;
    write_json(&dir.join("result.json"), &result)?;
    Ok(result)
}
