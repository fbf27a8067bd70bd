//! Helpers shared by the binary's end-to-end tests: run `echelon`, make a scratch directory,
//! read stderr and JSON outputs, and keep a spawned child from outliving its test.
#![allow(dead_code)] // each test file uses a different subset

pub mod browser;

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Output};

/// Runs the `echelon` binary with `args` and waits for it.
pub fn echelon(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_echelon"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// A fresh, empty directory unique to this test process, `group` and `name`, removed when the
/// guard is dropped, unless the test is failing (panicking), so that a failure leaves its files
/// to look at. It dereferences to its path.
pub fn scratch(group: &str, name: &str) -> Scratch {
    let dir = std::env::temp_dir().join(format!("echelon-{group}-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    Scratch(dir)
}

/// A scratch directory that removes itself when dropped by a passing test; see [`scratch`].
pub struct Scratch(PathBuf);

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = fs::remove_dir_all(&self.0);
        }
    }
}

/// The process's standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A JSON file parsed.
pub fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&fs::read_to_string(path).unwrap()).unwrap()
}

/// A spawned child process that is killed and waited for when the guard is dropped, so a test
/// that fails (panics) while its child runs never leaves it running. Every test that starts a
/// child with `spawn()` holds it in one; `.output()` and `.status()` wait for theirs.
pub struct ChildGuard(Option<Child>);

impl ChildGuard {
    /// Spawns `command` and guards the child.
    pub fn spawn(command: &mut Command) -> Self {
        Self(Some(command.spawn().expect("the child process starts")))
    }

    /// The child.
    pub fn child(&mut self) -> &mut Child {
        self.0
            .as_mut()
            .expect("the child is guarded until the guard is consumed")
    }

    /// Kills the child (if it is still running) and waits for it; its exit status.
    pub fn kill_and_wait(mut self) -> ExitStatus {
        let mut child = self.0.take().expect("guarded");
        let _ = child.kill(); // fails only when it has already exited
        child.wait().expect("the child is waited for")
    }
}

impl Drop for ChildGuard {
    fn drop(&mut self) {
        if let Some(mut child) = self.0.take() {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}
