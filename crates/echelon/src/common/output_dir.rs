//! The output policy: a command owns its `--out` directory through a manifest of what it wrote.
//!
//! Every command that writes files writes `manifest.json` into its output directory, listing
//! (relative to that directory) every file it has committed so far; the manifest is rewritten,
//! atomically, after each file. A later command into the same directory first removes exactly
//! the files the old manifest lists (and every `*.partial`, see [`super::output`]), so its
//! outputs are never mixed with an earlier command's; a directory that holds anything else
//! (files no manifest lists, e.g. a user's own, or an older echelon's outputs) is refused unless
//! `--force` is given, and with `--force` those files are left untouched.
//!
//! The manifest carries no time stamp, so the same command writes the same manifest.

use super::exit::CliError;
use super::output::{write_atomic, AtomicFile};
use anyhow::Context;
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use std::fs;
use std::path::{Component, Path, PathBuf};
use std::sync::{Arc, Mutex};

/// The manifest's file name, in the top output directory.
pub const MANIFEST: &str = "manifest.json";

/// What `manifest.json` holds.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
struct Manifest {
    /// Always `"echelon"`: tells the manifest from a user's file of the same name.
    tool: String,
    /// The command that wrote the directory (`run`, `compare`, …).
    command: String,
    /// Every file written so far, relative to the directory, `/`-separated, sorted.
    files: BTreeSet<String>,
}

/// The shared state of one output directory and its sub-directories.
#[derive(Debug)]
struct Shared {
    root: PathBuf,
    manifest: Mutex<Manifest>,
}

/// One command's output directory (or a sub-directory of it); every file written through it is
/// listed in the top directory's manifest. Cheap to clone and shareable between threads.
#[derive(Debug, Clone)]
pub struct OutputDir {
    shared: Arc<Shared>,
    /// This view's path relative to the top directory (empty for the top).
    prefix: PathBuf,
}

/// Why [`OutputDir::prepare`] would not take a directory: it holds files no manifest lists, or
/// a `manifest.json` that is not a usable echelon manifest. The message names the path.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct Refused(String);

/// What [`OutputDir::prepare`] found in the directory before the command writes.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Prepared {
    /// The command of the manifest it replaced, if any, and how many of its files it removed.
    pub replaced: Option<(String, usize)>,
    /// Files no manifest lists that `--force` left in place.
    pub kept_foreign: usize,
}

impl OutputDir {
    /// Takes `root` for `command`: creates it if missing, removes the files an earlier
    /// command's manifest lists (and every `*.partial`), and refuses — unless `force` — a
    /// directory holding anything else. Errors name the path.
    pub fn prepare(root: &Path, command: &str, force: bool) -> anyhow::Result<(Self, Prepared)> {
        fs::create_dir_all(root).with_context(|| format!("cannot create {}", root.display()))?;
        let manifest_path = root.join(MANIFEST);
        let old = match read_manifest(&manifest_path) {
            Ok(m) => m,
            Err(e) if force => {
                // A manifest we cannot trust lists nothing we may delete.
                let _ = e;
                None
            }
            Err(e) => return Err(e),
        };
        let listed: BTreeSet<String> = old.as_ref().map(|m| m.files.clone()).unwrap_or_default();
        let mut foreign = Vec::new();
        let mut partials = Vec::new();
        walk(root, root, &mut |rel, path| {
            if rel == MANIFEST || listed.contains(rel) {
                return;
            }
            if rel.ends_with(".partial") {
                partials.push(path.to_path_buf());
            } else {
                foreign.push(rel.to_string());
            }
        })?;
        if !foreign.is_empty() && !force {
            foreign.sort();
            let shown: Vec<&str> = foreign.iter().take(3).map(String::as_str).collect();
            let more = match foreign.len() - shown.len() {
                0 => String::new(),
                n => format!(" and {n} more"),
            };
            return Err(Refused(format!(
                "{} holds files no earlier echelon command listed in its {MANIFEST} ({}{more}); \
                 choose an empty or new --out, or pass --force to write beside them (they are \
                 left untouched)",
                root.display(),
                shown.join(", ")
            ))
            .into());
        }
        let mut removed = 0;
        for rel in &listed {
            let path = root.join(rel);
            match fs::remove_file(&path) {
                Ok(()) => removed += 1,
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => {
                    return Err(e)
                        .with_context(|| format!("cannot remove stale {}", path.display()))
                }
            }
            remove_empty_parents(root, &path);
        }
        for path in &partials {
            fs::remove_file(path)
                .with_context(|| format!("cannot remove stale {}", path.display()))?;
            remove_empty_parents(root, path);
        }
        let manifest = Manifest {
            tool: "echelon".into(),
            command: command.into(),
            files: BTreeSet::new(),
        };
        let dir = OutputDir {
            shared: Arc::new(Shared {
                root: root.to_path_buf(),
                manifest: Mutex::new(manifest),
            }),
            prefix: PathBuf::new(),
        };
        // Until the first file is committed the directory holds an empty manifest of this
        // command, so a killed command still leaves a directory its rerun may clean.
        dir.save_manifest()?;
        let prepared = Prepared {
            replaced: old.map(|m| (m.command, removed)),
            kept_foreign: if force { foreign.len() } else { 0 },
        };
        Ok((dir, prepared))
    }

    /// The sub-directory `rel` of this one, sharing the manifest (created on first write).
    pub fn join(&self, rel: impl AsRef<Path>) -> OutputDir {
        OutputDir {
            shared: Arc::clone(&self.shared),
            prefix: self.prefix.join(rel),
        }
    }

    /// This directory's path on disk.
    pub fn path(&self) -> PathBuf {
        self.shared.root.join(&self.prefix)
    }

    /// Starts writing `name` in this directory (through `name.partial`, see [`AtomicFile`]);
    /// it is listed once [`OutputDir::commit`] renames it into place.
    pub fn create(&self, name: &str) -> anyhow::Result<(AtomicFile, Listing)> {
        let dir = self.path();
        fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
        let path = dir.join(name);
        let file = AtomicFile::create(&path)
            .with_context(|| format!("cannot create {}", path.display()))?;
        Ok((
            file,
            Listing {
                rel: self.rel(name),
                path,
            },
        ))
    }

    /// Renames a file started by [`OutputDir::create`] into place and lists it.
    pub fn commit(&self, file: AtomicFile, listing: Listing) -> anyhow::Result<()> {
        file.commit()
            .with_context(|| format!("cannot write {}", listing.path.display()))?;
        self.list(listing.rel)
    }

    /// Writes `contents` to `name` in this directory, atomically, and lists it.
    pub fn write(&self, name: &str, contents: &[u8]) -> anyhow::Result<()> {
        let dir = self.path();
        fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
        let path = dir.join(name);
        write_atomic(&path, contents)
            .with_context(|| format!("cannot write {}", path.display()))?;
        self.list(self.rel(name))
    }

    /// `name`'s path relative to the top directory, `/`-separated.
    fn rel(&self, name: &str) -> String {
        let mut parts: Vec<String> = self
            .prefix
            .components()
            .map(|c| c.as_os_str().to_string_lossy().into_owned())
            .collect();
        parts.push(name.to_string());
        parts.join("/")
    }

    /// Adds `rel` to the manifest and saves it.
    fn list(&self, rel: String) -> anyhow::Result<()> {
        let changed = self
            .shared
            .manifest
            .lock()
            .map_err(|_| anyhow::anyhow!("the output manifest's lock was poisoned"))?
            .files
            .insert(rel);
        if changed {
            self.save_manifest()?;
        }
        Ok(())
    }

    /// Writes the manifest atomically (under its lock, so concurrent writers save in turn).
    fn save_manifest(&self) -> anyhow::Result<()> {
        let manifest = self
            .shared
            .manifest
            .lock()
            .map_err(|_| anyhow::anyhow!("the output manifest's lock was poisoned"))?;
        let json = serde_json::to_string_pretty(&*manifest)? + "\n";
        let path = self.shared.root.join(MANIFEST);
        write_atomic(&path, json.as_bytes())
            .with_context(|| format!("cannot write {}", path.display()))
    }
}

/// `--force`: the flag of every command that writes an output directory.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct ForceArg {
    /// Write into --out even when it holds files no earlier echelon command listed in its
    /// manifest.json (they are left untouched).
    #[arg(long)]
    pub force: bool,
}

impl ForceArg {
    /// Prepares `root` for `command` ([`OutputDir::prepare`]) and, unless `quiet`, says on
    /// stderr what it replaced or kept. A refusal is invalid input (exit 2), anything else an
    /// I/O error (exit 1).
    pub fn open(&self, root: &Path, command: &str, quiet: bool) -> Result<OutputDir, CliError> {
        let (dir, prepared) = OutputDir::prepare(root, command, self.force).map_err(|e| {
            if e.is::<Refused>() {
                CliError::Input(e.to_string())
            } else {
                CliError::Io(format!("{e:#}"))
            }
        })?;
        if !quiet {
            if let Some((previous, n)) = &prepared.replaced {
                if *n > 0 {
                    eprintln!(
                        "{}: removed the {n} files of an earlier `{previous}`",
                        root.display()
                    );
                }
            }
            if prepared.kept_foreign > 0 {
                eprintln!(
                    "{}: --force: writing beside {} files echelon did not write",
                    root.display(),
                    prepared.kept_foreign
                );
            }
        }
        Ok(dir)
    }
}

/// Which file an [`AtomicFile`] from [`OutputDir::create`] is, for [`OutputDir::commit`].
#[derive(Debug)]
pub struct Listing {
    rel: String,
    path: PathBuf,
}

impl Listing {
    /// The file's path on disk (its real name, not the `.partial`).
    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// Reads `path` as a manifest: `None` when it does not exist; an error naming it when it is not
/// one of ours or lists a path outside the directory.
fn read_manifest(path: &Path) -> anyhow::Result<Option<Manifest>> {
    let text = match fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(e).with_context(|| format!("cannot read {}", path.display())),
    };
    let unusable = |why: String| {
        anyhow::Error::from(Refused(format!(
            "{} is not an echelon output manifest ({why}); choose another --out, or pass \
             --force to write beside what is there",
            path.display()
        )))
    };
    let manifest: Manifest = serde_json::from_str(&text).map_err(|e| unusable(e.to_string()))?;
    if manifest.tool != "echelon" {
        return Err(unusable(format!("its tool is {:?}", manifest.tool)));
    }
    if let Some(bad) = manifest.files.iter().find(|f| !is_inside(f)) {
        return Err(unusable(format!("it lists {bad:?}, outside the directory")));
    }
    Ok(Some(manifest))
}

/// Whether `rel` is a plain relative path that stays inside its directory.
fn is_inside(rel: &str) -> bool {
    !rel.is_empty()
        && Path::new(rel)
            .components()
            .all(|c| matches!(c, Component::Normal(_)))
}

/// Calls `f(relative path, path)` for every file (and symbolic link) under `dir`, depth first;
/// symbolic links are not followed.
fn walk(root: &Path, dir: &Path, f: &mut dyn FnMut(&str, &Path)) -> anyhow::Result<()> {
    let entries = fs::read_dir(dir).with_context(|| format!("cannot read {}", dir.display()))?;
    let mut paths = Vec::new();
    for entry in entries {
        let entry = entry.with_context(|| format!("cannot read {}", dir.display()))?;
        let kind = entry
            .file_type()
            .with_context(|| format!("cannot read {}", entry.path().display()))?;
        paths.push((entry.path(), kind.is_dir()));
    }
    paths.sort();
    for (path, is_dir) in paths {
        if is_dir {
            walk(root, &path, f)?;
        } else {
            let rel = path.strip_prefix(root).unwrap_or(&path);
            let rel: Vec<String> = rel
                .components()
                .map(|c| c.as_os_str().to_string_lossy().into_owned())
                .collect();
            f(&rel.join("/"), &path);
        }
    }
    Ok(())
}

/// Removes the directories between `file` and `root` that are left empty.
fn remove_empty_parents(root: &Path, file: &Path) {
    let mut dir = file.parent();
    while let Some(d) = dir {
        if d == root || !d.starts_with(root) || fs::remove_dir(d).is_err() {
            break;
        }
        dir = d.parent();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    /// A fresh, empty directory for one test.
    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("echelon-outdir-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        dir
    }

    /// Every file under `dir`, relative, sorted.
    fn files(dir: &Path) -> Vec<String> {
        let mut v = Vec::new();
        walk(dir, dir, &mut |rel, _| v.push(rel.to_string())).unwrap();
        v.sort();
        v
    }

    /// A second command into a used directory leaves exactly its own files and the manifest:
    /// the first command's files it did not rewrite (a sub-directory among them), and any
    /// `.partial`, are gone; the manifest lists exactly what is there.
    #[test]
    fn a_rerun_leaves_only_its_own_files() {
        let root = scratch("rerun");
        let (out, p) = OutputDir::prepare(&root, "compare", false).unwrap();
        assert_eq!(p, Prepared::default());
        out.write("compare.csv", b"a\n").unwrap();
        out.join("fixed_time_smc")
            .write("summary.json", b"{}")
            .unwrap();
        let (mut f, listing) = out.join("proposed").create("timeseries.csv").unwrap();
        f.write_all(b"t\n").unwrap();
        out.commit(f, listing).unwrap();
        // A killed writer's leftover.
        let (mut left, _) = out.join("proposed").create("summary.json").unwrap();
        left.write_all(b"{").unwrap();
        left.flush().unwrap();
        drop(left);
        assert_eq!(
            files(&root),
            [
                "compare.csv",
                "fixed_time_smc/summary.json",
                "manifest.json",
                "proposed/summary.json.partial",
                "proposed/timeseries.csv"
            ]
        );
        let (out, p) = OutputDir::prepare(&root, "run", false).unwrap();
        assert_eq!(p.replaced, Some(("compare".to_string(), 3)));
        out.write("summary.json", b"{}").unwrap();
        assert_eq!(files(&root), ["manifest.json", "summary.json"]);
        assert!(
            !root.join("fixed_time_smc").exists(),
            "an emptied directory stayed"
        );
        let m = read_manifest(&root.join(MANIFEST)).unwrap().unwrap();
        assert_eq!(m.command, "run");
        assert_eq!(m.files.into_iter().collect::<Vec<_>>(), ["summary.json"]);
        let _ = fs::remove_dir_all(&root);
    }

    /// A directory holding a file no manifest lists is refused, naming the directory and the
    /// file, and nothing in it is touched; `--force` writes beside it and keeps it.
    #[test]
    fn foreign_files_are_refused_unless_forced_and_never_removed() {
        let root = scratch("foreign");
        fs::create_dir_all(root.join("notes")).unwrap();
        fs::write(root.join("notes/mine.txt"), b"keep me").unwrap();
        let e = OutputDir::prepare(&root, "run", false)
            .unwrap_err()
            .to_string();
        assert!(e.contains(&root.display().to_string()), "{e}");
        assert!(e.contains("notes/mine.txt") && e.contains("--force"), "{e}");
        assert_eq!(files(&root), ["notes/mine.txt"], "a refused command wrote");
        let (out, p) = OutputDir::prepare(&root, "run", true).unwrap();
        assert_eq!(p.kept_foreign, 1);
        out.write("summary.json", b"{}").unwrap();
        // A rerun with --force again removes its own file but not the foreign one.
        let (_, p) = OutputDir::prepare(&root, "run", true).unwrap();
        assert_eq!(p.replaced, Some(("run".to_string(), 1)));
        assert_eq!(files(&root), ["manifest.json", "notes/mine.txt"]);
        assert_eq!(fs::read(root.join("notes/mine.txt")).unwrap(), b"keep me");
        let _ = fs::remove_dir_all(&root);
    }

    /// A manifest that is not ours, or that lists a path outside the directory, is an error
    /// naming it, and nothing outside is removed even with `--force`.
    #[test]
    fn a_manifest_escaping_the_directory_deletes_nothing() {
        let root = scratch("escape");
        let outside = scratch("escape-victim");
        fs::create_dir_all(&outside).unwrap();
        fs::write(outside.join("precious"), b"x").unwrap();
        fs::create_dir_all(&root).unwrap();
        let rel = format!(
            "../{}/precious",
            outside.file_name().unwrap().to_string_lossy()
        );
        let forged = serde_json::json!({"tool": "echelon", "command": "run", "files": [rel]});
        fs::write(root.join(MANIFEST), forged.to_string()).unwrap();
        let e = OutputDir::prepare(&root, "run", false)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("outside the directory") && e.contains(MANIFEST),
            "{e}"
        );
        OutputDir::prepare(&root, "run", true).unwrap();
        assert!(
            outside.join("precious").exists(),
            "a forged manifest deleted a file"
        );
        fs::write(root.join(MANIFEST), b"{not json").unwrap();
        let e = OutputDir::prepare(&root, "run", false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("is not an echelon output manifest"), "{e}");
        let _ = fs::remove_dir_all(&root);
        let _ = fs::remove_dir_all(&outside);
    }

    /// Relative paths: only plain components count as inside.
    #[test]
    fn inside_means_plain_components() {
        assert!(is_inside("a/b.csv"));
        for bad in ["", "/etc/passwd", "../x", "a/../../x", "./a"] {
            assert!(!is_inside(bad), "{bad}");
        }
    }
}
