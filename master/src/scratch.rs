//! Private scratch folders (an unzipped FMU or SSP archive) that a killed
//! process does not leak for ever.
//!
//! A folder is a `tempfile::TempDir`, removed when its owner drops it. A
//! process killed by SIGKILL (a timeout, a crash test, an out-of-memory
//! kill) never drops it, and an FMU unzipped per run is megabytes left in
//! the temporary directory each time. So each folder holds a lock file
//! that its owner keeps locked (an advisory lock on an open file, which the
//! kernel releases however the process ends), and a process's first
//! folder of a prefix removes the folders of that prefix whose lock nobody
//! holds. The lock file sits beside the folder's content (in `content/`),
//! so an unzipped archive holds exactly its own files.
//!
//! Why a lock and not the owner's process id: a pid says nothing across
//! pid namespaces (two containers sharing `/tmp`) and is reused; a lock is
//! held by exactly the live owner.
//!
//! Assumption: a folder is removed only when it is older than
//! [`MIN_AGE`] as well, so a folder another process has just created and
//! not yet locked (a window of microseconds) is never taken for stale; a
//! folder with no lock file at all (made by a version before this module,
//! or killed between creating and locking) needs [`MIN_AGE_UNLOCKED`].

use std::fs::File;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{Duration, SystemTime};

/// The lock file inside each scratch folder.
const LOCK_FILE: &str = ".pneutronic-lock";

/// The folder, inside a scratch folder, its user gets.
const CONTENT: &str = "content";

/// A folder with a lock file nobody holds is stale once it is this old.
pub const MIN_AGE: Duration = Duration::from_secs(10);

/// A folder without a lock file is stale once it is this old.
pub const MIN_AGE_UNLOCKED: Duration = Duration::from_secs(24 * 3600);

/// A scratch folder in the system's temporary directory, removed on drop,
/// locked while it lives.
#[derive(Debug)]
pub struct ScratchDir {
    // Field order matters: the lock is released before the folder is
    // removed (Windows cannot remove a folder with an open file in it).
    _lock: File,
    _dir: tempfile::TempDir,
    content: PathBuf,
}

impl ScratchDir {
    /// Make a folder named `prefix` + a random suffix. The first folder of
    /// a prefix in a process removes the stale folders of that prefix
    /// first: once is enough, since this process's own folders cannot go
    /// stale while it lives, and a sweep makes hundreds of folders. Errors
    /// there are ignored: another process may be removing the same folder.
    pub fn new(prefix: &str) -> io::Result<Self> {
        let parent = std::env::temp_dir();
        if first_of_prefix(prefix) {
            remove_stale(&parent, prefix, MIN_AGE, MIN_AGE_UNLOCKED);
        }
        let dir = tempfile::Builder::new()
            .prefix(prefix)
            .tempdir_in(&parent)?;
        let lock = File::create(dir.path().join(LOCK_FILE))?;
        lock.lock()?;
        let content = dir.path().join(CONTENT);
        std::fs::create_dir(&content)?;
        Ok(Self {
            _lock: lock,
            _dir: dir,
            content,
        })
    }

    /// The empty folder to use (removed with the scratch folder).
    pub fn path(&self) -> &Path {
        &self.content
    }
}

/// Whether this is the first call with `prefix` in this process.
fn first_of_prefix(prefix: &str) -> bool {
    static SWEPT: Mutex<Vec<String>> = Mutex::new(Vec::new());
    // A poisoned lock only means another thread panicked while holding
    // it; the list is still whole.
    let mut swept = SWEPT.lock().unwrap_or_else(|e| e.into_inner());
    if swept.iter().any(|p| p == prefix) {
        return false;
    }
    swept.push(prefix.to_string());
    true
}

/// Remove the folders `parent/prefix*` that no live process owns: a lock
/// file nobody holds and older than `min_age`, or no lock file and older
/// than `min_age_unlocked`. Returns the folders removed.
pub fn remove_stale(
    parent: &Path,
    prefix: &str,
    min_age: Duration,
    min_age_unlocked: Duration,
) -> Vec<PathBuf> {
    let mut removed = Vec::new();
    let Ok(entries) = std::fs::read_dir(parent) else {
        return removed;
    };
    let now = SystemTime::now();
    for entry in entries.flatten() {
        let starts = entry
            .file_name()
            .to_str()
            .is_some_and(|n| n.starts_with(prefix) && n.len() > prefix.len());
        // `file_type` does not follow symbolic links: a link named like a
        // scratch folder is never followed into.
        if !starts || !entry.file_type().is_ok_and(|t| t.is_dir()) {
            continue;
        }
        let path = entry.path();
        if is_stale(&path, now, min_age, min_age_unlocked) && std::fs::remove_dir_all(&path).is_ok()
        {
            removed.push(path);
        }
    }
    removed
}

fn is_stale(dir: &Path, now: SystemTime, min_age: Duration, min_age_unlocked: Duration) -> bool {
    let age = |p: &Path| {
        std::fs::metadata(p)
            .and_then(|m| m.modified())
            .ok()
            .and_then(|t| now.duration_since(t).ok())
    };
    let Some(dir_age) = age(dir) else {
        return false;
    };
    let lock_path = dir.join(LOCK_FILE);
    match File::options().read(true).open(&lock_path) {
        // Taking the lock proves its owner gone; it is released when the
        // handle drops, before the folder is removed.
        Ok(lock) => dir_age >= min_age && matches!(lock.try_lock(), Ok(())),
        Err(e) if e.kind() == io::ErrorKind::NotFound => dir_age >= min_age_unlocked,
        Err(_) => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PREFIX: &str = "scratch-test-";

    fn folder(parent: &Path, name: &str, locked: bool) -> (PathBuf, Option<File>) {
        let dir = parent.join(format!("{PREFIX}{name}"));
        std::fs::create_dir(&dir).unwrap();
        std::fs::write(dir.join("modelDescription.xml"), "<x/>").unwrap();
        let lock = locked.then(|| {
            let f = File::create(dir.join(LOCK_FILE)).unwrap();
            f.lock().unwrap();
            f
        });
        (dir, lock)
    }

    #[test]
    fn a_folder_whose_lock_is_held_is_kept_and_removed_once_released() {
        let parent = tempfile::tempdir().unwrap();
        let (dir, lock) = folder(parent.path(), "live", true);
        let none = remove_stale(parent.path(), PREFIX, Duration::ZERO, Duration::ZERO);
        assert!(none.is_empty(), "removed a folder in use: {none:?}");
        assert!(dir.join("modelDescription.xml").is_file());
        drop(lock);
        let removed = remove_stale(parent.path(), PREFIX, Duration::ZERO, Duration::ZERO);
        assert_eq!(removed, vec![dir.clone()]);
        assert!(!dir.exists());
    }

    #[test]
    fn a_young_folder_is_kept_even_unlocked() {
        let parent = tempfile::tempdir().unwrap();
        let (dir, lock) = folder(parent.path(), "young", true);
        drop(lock);
        let (bare, _) = folder(parent.path(), "bare", false);
        let hour = Duration::from_secs(3600);
        assert!(remove_stale(parent.path(), PREFIX, hour, hour).is_empty());
        assert!(dir.is_dir() && bare.is_dir());
        // Without a lock file only the longer age counts.
        let removed = remove_stale(parent.path(), PREFIX, Duration::ZERO, hour);
        assert_eq!(removed, vec![dir]);
        assert!(bare.is_dir());
    }

    #[test]
    fn only_folders_of_the_prefix_are_touched() {
        let parent = tempfile::tempdir().unwrap();
        let other = parent.path().join("someone-else");
        std::fs::create_dir(&other).unwrap();
        let exact = parent.path().join(PREFIX);
        std::fs::create_dir(&exact).unwrap();
        let file = parent.path().join(format!("{PREFIX}file"));
        std::fs::write(&file, "not a folder").unwrap();
        let removed = remove_stale(parent.path(), PREFIX, Duration::ZERO, Duration::ZERO);
        assert!(removed.is_empty(), "{removed:?}");
        assert!(other.is_dir() && exact.is_dir() && file.is_file());
    }

    #[test]
    fn only_the_first_folder_of_a_prefix_sweeps() {
        assert!(first_of_prefix("scratch-test-once-"));
        assert!(!first_of_prefix("scratch-test-once-"));
        assert!(first_of_prefix("scratch-test-other-"));
    }

    #[test]
    fn a_live_scratch_dir_survives_another_sweep_and_goes_on_drop() {
        let a = ScratchDir::new("pneutronic-scratch-test-").unwrap();
        assert_eq!(std::fs::read_dir(a.path()).unwrap().count(), 0);
        let path = a.path().parent().unwrap().to_path_buf();
        let removed = remove_stale(
            &std::env::temp_dir(),
            "pneutronic-scratch-test-",
            Duration::ZERO,
            MIN_AGE_UNLOCKED,
        );
        assert!(!removed.contains(&path), "swept a live folder");
        assert!(path.join(LOCK_FILE).is_file());
        drop(a);
        assert!(!path.exists());
    }

    /// The case this module exists for: the owner is killed with SIGKILL
    /// and cannot clean up. `flock(1)` (util-linux) holds the lock in a
    /// child process, as the killed owner did.
    #[cfg(target_os = "linux")]
    #[test]
    fn the_folder_of_a_killed_owner_is_removed() {
        use std::process::Command;
        let parent = tempfile::tempdir().unwrap();
        let (dir, _) = folder(parent.path(), "killed", false);
        let lock_path = dir.join(LOCK_FILE);
        // One process holding the lock on fd 9 (`exec`: no shell left
        // behind to keep it after the kill).
        let Ok(mut child) = Command::new("sh")
            .args(["-c", "exec 9>\"$0\" && flock 9 && exec sleep 60"])
            .arg(&lock_path)
            .spawn()
        else {
            eprintln!("skipped: no sh on this machine");
            return;
        };
        // Wait until the child holds the lock.
        let held = (0..500).any(|_| {
            std::thread::sleep(Duration::from_millis(10));
            File::options()
                .read(true)
                .open(&lock_path)
                .is_ok_and(|f| matches!(f.try_lock(), Err(std::fs::TryLockError::WouldBlock)))
        });
        assert!(held, "the child never took the lock");
        assert!(remove_stale(parent.path(), PREFIX, Duration::ZERO, Duration::ZERO).is_empty());
        child.kill().unwrap(); // SIGKILL on Unix
        child.wait().unwrap();
        let removed = remove_stale(parent.path(), PREFIX, Duration::ZERO, Duration::ZERO);
        assert_eq!(removed, vec![dir]);
    }
}
