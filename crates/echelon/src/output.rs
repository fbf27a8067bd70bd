//! Output files written atomically: a temporary file in the same directory, then a rename, so a
//! killed run never leaves a truncated file that looks complete.
//!
//! The `.partial` convention: `NAME` is written as `NAME.partial` (e.g. `timeseries.csv.partial`
//! while a run is going) and renamed to `NAME` only once it is complete and synced. A file
//! ending in `.partial` is never an output: it is what a killed or failed run left behind, and
//! the next run into the same directory removes it. `summary.json` is written last, so its
//! presence means the run (completed or diverged, see its `status`) finished writing.

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// A file being written; it appears under its real name only on `commit`.
pub struct AtomicFile {
    tmp: PathBuf,
    dest: PathBuf,
    writer: BufWriter<File>,
}

impl AtomicFile {
    /// Starts writing `dest` (through `dest.partial`).
    pub fn create(dest: &Path) -> io::Result<Self> {
        let mut name = dest.file_name().unwrap_or_default().to_os_string();
        name.push(".partial");
        let tmp = dest.with_file_name(name);
        let writer = BufWriter::with_capacity(1 << 20, File::create(&tmp)?);
        Ok(Self {
            tmp,
            dest: dest.to_path_buf(),
            writer,
        })
    }

    /// The writer.
    pub fn writer(&mut self) -> &mut BufWriter<File> {
        &mut self.writer
    }

    /// Flushes, syncs and renames into place.
    pub fn commit(self) -> io::Result<()> {
        let file = self.writer.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        fs::rename(&self.tmp, &self.dest)
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.writer.write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.writer.flush()
    }
}

/// Writes `contents` to `dest` atomically.
pub fn write_atomic(dest: &Path, contents: &[u8]) -> io::Result<()> {
    let mut f = AtomicFile::create(dest)?;
    f.writer().write_all(contents)?;
    f.commit()
}
