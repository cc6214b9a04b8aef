//! An advisory lock on an output folder, so that two slipmap processes never write into one
//! folder at once (overlapping nightly runs): the second is refused, naming the folder and the
//! pid of the process that holds it.
//!
//! The lock is an OS file lock (`flock`, through fs2) on `DIR/.slipmap.lock`, which holds the
//! holder's pid and command line. The OS releases the lock when its process dies, however it
//! dies; a lock file that still names a pid but is not locked was left by a process that is gone,
//! and is taken over ([`FolderLock::stale`] says by whom, for the caller to tell). The file is
//! kept (emptied) on release: deleting it would let a third process lock a new file while a second
//! still waits on the old one.

use std::fs::{self, File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use fs2::FileExt;

/// Name of the lock file inside a locked folder.
pub const LOCK_FILE: &str = ".slipmap.lock";

/// Why a folder could not be locked (all are bad input: another `--out` is the fix).
#[derive(Debug, thiserror::Error)]
pub enum LockError {
    #[error("--out {}: is a file; expected a folder (it is created if missing)", dir.display())]
    NotAFolder { dir: PathBuf },
    #[error("--out {}: cannot use this folder: {}: {source}", dir.display(), what.display())]
    Unusable { dir: PathBuf, what: PathBuf, source: std::io::Error },
    #[error(
        "--out {} is in use by another slipmap process ({}; lock {}): wait for it to finish, or choose another --out",
        dir.display(),
        holder.as_ref().map_or_else(|| "its pid not yet written".to_string(), |(pid, cmd)| format!("pid {pid}: {cmd}")),
        lock.display()
    )]
    InUse { dir: PathBuf, holder: Option<(u32, String)>, lock: PathBuf },
}

/// Held while the folder is in use; released (and emptied) when dropped.
#[derive(Debug)]
pub struct FolderLock {
    file: File,
    stale: Option<(u32, String)>,
}

impl FolderLock {
    /// The (pid, command line) of a process that ended without releasing the lock taken over.
    pub fn stale(&self) -> Option<&(u32, String)> {
        self.stale.as_ref()
    }
}

/// Create `dir` if needed and lock it for this process, or refuse naming the pid that holds it.
pub fn lock_folder(dir: &Path) -> Result<FolderLock, LockError> {
    let bad = |source: std::io::Error, what: &Path| LockError::Unusable { dir: dir.into(), what: what.into(), source };
    if dir.exists() && !dir.is_dir() {
        return Err(LockError::NotAFolder { dir: dir.into() });
    }
    fs::create_dir_all(dir).map_err(|e| bad(e, dir))?;
    let path = dir.join(LOCK_FILE);
    let mut file = OpenOptions::new().read(true).write(true).create(true).truncate(false).open(&path).map_err(|e| bad(e, &path))?;
    if file.try_lock_exclusive().is_err() {
        // Held: say by whom (the holder writes its pid right after locking; an empty file means it
        // is between the two).
        return Err(LockError::InUse { dir: dir.into(), holder: holder(&mut file), lock: path });
    }
    let stale = holder(&mut file);
    let me = format!("{}\n{}\n", std::process::id(), std::env::args().collect::<Vec<_>>().join(" "));
    let write = |f: &mut File| -> std::io::Result<()> {
        f.set_len(0)?;
        f.seek(SeekFrom::Start(0))?;
        f.write_all(me.as_bytes())?;
        f.sync_data()
    };
    write(&mut file).map_err(|e| bad(e, &path))?;
    Ok(FolderLock { file, stale })
}

/// The (pid, command line) a lock file names, if any.
fn holder(file: &mut File) -> Option<(u32, String)> {
    let mut text = String::new();
    file.seek(SeekFrom::Start(0)).ok()?;
    file.read_to_string(&mut text).ok()?;
    let mut lines = text.lines();
    let pid = lines.next()?.trim().parse().ok()?;
    Some((pid, lines.next().unwrap_or("").to_string()))
}

impl Drop for FolderLock {
    fn drop(&mut self) {
        // Emptied first, so a lock found unlocked but naming a pid really is stale.
        let _ = self.file.set_len(0);
        let _ = self.file.unlock();
    }
}
