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

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;

    /// A fresh, empty directory for one test.
    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("echelon-output-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// The names in `dir`, sorted.
    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    /// While an `AtomicFile` is written (even flushed), only `NAME.partial` exists and the real
    /// name is absent; `commit` renames it into place with the whole content and leaves no
    /// partial.
    #[test]
    fn the_real_name_appears_only_on_commit() {
        let dir = scratch("commit");
        let dest = dir.join("summary.json");
        let mut f = AtomicFile::create(&dest).unwrap();
        f.write_all(b"{\"status\": ").unwrap();
        f.flush().unwrap();
        assert!(!dest.exists(), "the real name exists before commit");
        assert_eq!(
            names(&dir),
            ["summary.json.partial"],
            "only the partial exists"
        );
        assert_eq!(
            fs::read(dir.join("summary.json.partial")).unwrap(),
            b"{\"status\": "
        );
        f.writer().write_all(b"\"completed\"}\n").unwrap();
        assert!(!dest.exists(), "the real name exists before commit");
        f.commit().unwrap();
        assert_eq!(names(&dir), ["summary.json"], "commit left other files");
        assert_eq!(fs::read(&dest).unwrap(), b"{\"status\": \"completed\"}\n");
        let _ = fs::remove_dir_all(&dir);
    }

    /// An `AtomicFile` dropped without `commit` (a failed or killed writer) leaves only its
    /// `.partial`: the real name stays absent, or keeps its earlier content untouched.
    #[test]
    fn a_file_dropped_without_commit_leaves_only_its_partial() {
        let dir = scratch("drop");
        let dest = dir.join("timeseries.csv");
        {
            let mut f = AtomicFile::create(&dest).unwrap();
            f.write_all(b"t,agent\n0,1\n").unwrap();
        }
        assert_eq!(
            names(&dir),
            ["timeseries.csv.partial"],
            "a dropped write is under its real name"
        );
        let old = b"t,agent\n0,1\n0.01,1\n";
        fs::write(&dest, old).unwrap();
        {
            let mut f = AtomicFile::create(&dest).unwrap();
            f.write_all(b"t,agent\n").unwrap();
            f.flush().unwrap();
        }
        assert_eq!(
            names(&dir),
            ["timeseries.csv", "timeseries.csv.partial"],
            "a dropped write did not leave its partial beside the earlier file"
        );
        assert_eq!(
            fs::read(&dest).unwrap(),
            old,
            "the earlier file was touched"
        );
        let _ = fs::remove_dir_all(&dir);
    }

    /// `write_atomic` over an existing, longer file leaves exactly the new content (a write
    /// that does not truncate would leave the old tail) and no partial.
    #[test]
    fn an_existing_file_is_replaced_whole() {
        let dir = scratch("replace");
        let dest = dir.join("report.md");
        fs::write(&dest, "old ".repeat(10_000)).unwrap();
        write_atomic(&dest, b"new\n").unwrap();
        let got = fs::read(&dest).unwrap();
        assert!(
            got == b"new\n",
            "the file holds {} bytes, not the 4 written: the old tail survived",
            got.len()
        );
        assert_eq!(names(&dir), ["report.md"], "a partial was left");
        let _ = fs::remove_dir_all(&dir);
    }

    /// Readers never see a mix of old and new content: one that opened the file before a
    /// replacement reads the old content to its end, whole, even across `write_atomic` (a file
    /// rewritten in place would hand it the new bytes, or none, from where it was); one that
    /// opens while an `AtomicFile` is being written sees the old content whole; one that opens
    /// after the commit sees the new content whole.
    #[test]
    fn readers_never_see_a_mix() {
        let dir = scratch("readers");
        let dest = dir.join("table2.csv");
        let old: Vec<u8> = (0..64 * 1024).map(|i| b'a' + (i % 26) as u8).collect();
        let new: Vec<u8> = (0..16 * 1024).map(|i| b'0' + (i % 10) as u8).collect();
        fs::write(&dest, &old).unwrap();
        // A reader in the middle of the file when it is replaced.
        let mut reader = File::open(&dest).unwrap();
        let mut seen = vec![0; old.len() / 2];
        reader.read_exact(&mut seen).unwrap();
        write_atomic(&dest, &new).unwrap();
        reader.read_to_end(&mut seen).unwrap();
        assert!(seen == old, "a reader saw a mix of the old and new content");
        assert!(fs::read(&dest).unwrap() == new);
        // Readers opening during and after an AtomicFile's write.
        let mut f = AtomicFile::create(&dest).unwrap();
        f.write_all(&old[..old.len() / 2]).unwrap();
        f.flush().unwrap();
        assert!(
            fs::read(&dest).unwrap() == new,
            "a reader saw a half-written file"
        );
        f.write_all(&old[old.len() / 2..]).unwrap();
        f.flush().unwrap();
        assert!(
            fs::read(&dest).unwrap() == new,
            "a reader saw a half-written file"
        );
        f.commit().unwrap();
        assert!(fs::read(&dest).unwrap() == old);
        let _ = fs::remove_dir_all(&dir);
    }
}
