//! Output files written as one: every output is staged in a temporary file next to it; only when
//! all are complete are they moved into place, and a failure anywhere leaves every file that was
//! there before byte-identical (#14).
//!
//! - Staging: `.poe-tmp-<pid>-<name>` in the output's directory, synced. A SIGINT, SIGTERM or
//!   SIGHUP while staged removes them (exit 130, 143, 129); temp files of a process that no longer
//!   runs (after a SIGKILL) are removed by the next run that writes into that directory.
//! - Commit: a regular file (or nothing) at the output path is replaced by a rename, the file it
//!   replaces first kept as a hard link `.poe-bak-<pid>-<name>` until every rename succeeded and
//!   restored if one fails; the new file gets the old one's mode (and owner where permitted). A
//!   symlink is followed (its target is replaced, the link kept). Anything else (`/dev/null`, a
//!   FIFO, a device) is written through, like a shell redirection, never replaced.
//! - Standard output (`-o -`): staged in the temporary directory (`$TMPDIR`, else /tmp) like any
//!   output, and copied to stdout at commit, after every other output was written through and
//!   before any rename; nothing reaches stdout if planning or staging fails.
//! - The window that remains: between two renames of a commit, a crash (SIGKILL, power loss)
//!   can leave the first output new and the second old, with its backup beside it.

use std::ffi::{CString, OsString};
use std::fs::{self, File};
use std::io::{self, Write};
use std::os::unix::ffi::OsStrExt;
use std::os::unix::fs::{MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicPtr, Ordering};

/// Prefixes of the files a transaction leaves beside an output while it runs.
const TEMP_PREFIX: &str = ".poe-tmp-";
const BACKUP_PREFIX: &str = ".poe-bak-";

/// One staged output.
struct Staged {
    flag: &'static str,
    /// Where the user asked for it (after following a symlink).
    target: PathBuf,
    tmp: PathBuf,
}

/// A set of outputs being written.
#[derive(Default)]
pub struct Transaction {
    staged: Vec<Staged>,
}

impl Transaction {
    /// Stages the output `path` of `flag`: `write` fills a temporary file beside it, which is synced.
    ///
    /// # Errors
    /// The file cannot be created or written (the message names the flag, the file and the OS
    /// reason); the temporary file is removed.
    pub fn stage(
        &mut self,
        flag: &'static str,
        path: &Path,
        write: impl FnOnce(File) -> anyhow::Result<()>,
    ) -> anyhow::Result<()> {
        let target = if is_stdout(path) { path.to_path_buf() } else { resolve(path) };
        let temp_dir = std::env::temp_dir();
        let dir = if is_stdout(path) { temp_dir.as_path() } else { parent(&target) };
        remove_stale(dir);
        let name = target.file_name().map(|n| n.to_os_string()).unwrap_or_else(|| OsString::from("out"));
        let tmp = dir.join(short_name(TEMP_PREFIX, &name));
        let slot = register(&tmp);
        let result = File::create(&tmp)
            .map_err(|e| anyhow::anyhow!("{flag} {}: cannot create a file in {}: {e}", path.display(), dir.display()))
            .and_then(write);
        if let Err(e) = result {
            let _ = fs::remove_file(&tmp);
            unregister(slot);
            return Err(e);
        }
        self.staged.push(Staged { flag, target, tmp });
        Ok(())
    }

    /// Moves every staged output into place (see the module docs).
    ///
    /// # Errors
    /// A write-through or a rename failed; every pre-existing output is restored and every
    /// temporary and backup file removed.
    pub fn commit(mut self) -> anyhow::Result<()> {
        hold_for_tests();
        let staged = std::mem::take(&mut self.staged);
        // Write-through targets first: nothing has been replaced yet if one fails.
        for s in staged.iter().filter(|s| is_special(&s.target)) {
            if let Err(e) = copy_through(&s.tmp, &s.target) {
                discard(&staged);
                if is_stdout(&s.target) {
                    anyhow::bail!("{} -: cannot write to standard output: {e}", s.flag);
                }
                anyhow::bail!("{} {}: cannot write: {e}", s.flag, s.target.display());
            }
        }
        let regular: Vec<&Staged> = staged.iter().filter(|s| !is_special(&s.target)).collect();
        let mut backups: Vec<Option<PathBuf>> = Vec::new();
        for s in &regular {
            let backup = match fs::symlink_metadata(&s.target) {
                Ok(old) => {
                    let _ = fs::set_permissions(&s.tmp, fs::Permissions::from_mode(old.mode() & 0o7777));
                    let _ = std::os::unix::fs::chown(&s.tmp, Some(old.uid()), Some(old.gid()));
                    let name = s.target.file_name().unwrap_or_default().to_os_string();
                    let b = parent(&s.target).join(short_name(BACKUP_PREFIX, &name));
                    let _ = fs::remove_file(&b);
                    match fs::hard_link(&s.target, &b).or_else(|_| fs::copy(&s.target, &b).map(|_| ())) {
                        Ok(()) => Some(b),
                        Err(e) => {
                            restore(&regular, &backups);
                            discard(&staged);
                            anyhow::bail!("{} {}: cannot keep a backup of it: {e}", s.flag, s.target.display());
                        }
                    }
                }
                Err(_) => None,
            };
            backups.push(backup);
        }
        for (k, s) in regular.iter().enumerate() {
            if let Err(e) = fs::rename(&s.tmp, &s.target) {
                restore(&regular[..k], &backups[..k]);
                discard(&staged);
                for b in backups.iter().flatten() {
                    let _ = fs::remove_file(b);
                }
                anyhow::bail!("{} {}: cannot write the file: {e}", s.flag, s.target.display());
            }
        }
        for b in backups.iter().flatten() {
            let _ = fs::remove_file(b);
        }
        for s in &regular {
            if let Ok(d) = File::open(parent(&s.target)) {
                let _ = d.sync_all();
            }
        }
        discard(&staged);
        Ok(())
    }
}

impl Drop for Transaction {
    /// An uncommitted transaction removes its temporary files (and every transaction forgets
    /// them for the signal handler).
    fn drop(&mut self) {
        discard(&self.staged);
        clear_registry();
    }
}

/// Test hook: `POE_TEST_HOLD_STAGED_MS=N` sleeps N ms with every output staged, so that a test
/// can signal the process while the temporary files exist (tests/cli_outputs.rs).
fn hold_for_tests() {
    if let Some(ms) = std::env::var("POE_TEST_HOLD_STAGED_MS").ok().and_then(|v| v.parse::<u64>().ok()) {
        std::thread::sleep(std::time::Duration::from_millis(ms.min(60_000)));
    }
}

/// Puts back the files the first renames replaced (or removes what they created).
fn restore(done: &[&Staged], backups: &[Option<PathBuf>]) {
    for (s, b) in done.iter().zip(backups) {
        match b {
            Some(b) => {
                let _ = fs::rename(b, &s.target);
            }
            None => {
                let _ = fs::remove_file(&s.target);
            }
        }
    }
}

fn discard(staged: &[Staged]) {
    for s in staged {
        let _ = fs::remove_file(&s.tmp);
    }
}

/// The output's directory ("." for a bare name).
fn parent(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// `path`, following a symlink at it to the file it names.
fn resolve(path: &Path) -> PathBuf {
    match fs::read_link(path) {
        Ok(to) if to.is_absolute() => to,
        Ok(to) => parent(path).join(to),
        Err(_) => path.to_path_buf(),
    }
}

/// Whether `path` is `-`, standard output.
pub fn is_stdout(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// Whether something other than a regular file (or nothing) is at `path`; `-` (stdout) is.
pub fn is_special(path: &Path) -> bool {
    is_stdout(path) || fs::metadata(path).is_ok_and(|m| !m.is_file())
}

fn copy_through(from: &Path, to: &Path) -> io::Result<()> {
    if is_stdout(to) {
        let mut out = io::stdout().lock();
        io::copy(&mut File::open(from)?, &mut out)?;
        return out.flush();
    }
    let mut out = fs::OpenOptions::new().write(true).truncate(true).open(to)?;
    io::copy(&mut File::open(from)?, &mut out)?;
    out.flush()
}

/// `prefix<pid>-<name>`, cut so that it stays within NAME_MAX (255 bytes) for any legal name.
fn short_name(prefix: &str, name: &std::ffi::OsStr) -> OsString {
    let head = format!("{prefix}{}-", std::process::id());
    let bytes = name.as_bytes();
    let keep = bytes.len().min(255 - head.len());
    let mut s = OsString::from(head);
    s.push(std::ffi::OsStr::from_bytes(&bytes[..keep]));
    s
}

/// Removes `.poe-tmp-<pid>-*` and `.poe-bak-<pid>-*` files in `dir` whose process is gone
/// (left by a run that was killed). Linux: a process runs while /proc/<pid> exists.
fn remove_stale(dir: &Path) {
    if !Path::new("/proc/self").exists() {
        return;
    }
    let Ok(entries) = fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(name) = name.to_str() else { continue };
        let Some(rest) = name.strip_prefix(TEMP_PREFIX).or_else(|| name.strip_prefix(BACKUP_PREFIX)) else {
            continue;
        };
        let Some((pid, _)) = rest.split_once('-') else { continue };
        if pid.parse::<u32>().is_ok() && !Path::new("/proc").join(pid).exists() {
            let _ = fs::remove_file(e.path());
        }
    }
}

// ------------------------------------------------------------------ signals

/// Temporary files to remove if a signal ends the process: C strings leaked while registered, so
/// the handler only reads pointers and calls unlink and _exit (async-signal-safe).
static REGISTERED: [AtomicPtr<libc::c_char>; 16] = [const { AtomicPtr::new(std::ptr::null_mut()) }; 16];

fn register(path: &Path) -> Option<usize> {
    install_handlers();
    let c = CString::new(path.as_os_str().as_bytes()).ok()?.into_raw();
    for (i, slot) in REGISTERED.iter().enumerate() {
        if slot.compare_exchange(std::ptr::null_mut(), c, Ordering::SeqCst, Ordering::SeqCst).is_ok() {
            return Some(i);
        }
    }
    // More than 16 files at once: not covered by the handler (they are still removed on errors).
    // SAFETY: `c` came from CString::into_raw above and was not stored.
    drop(unsafe { CString::from_raw(c) });
    None
}

fn unregister(slot: Option<usize>) {
    if let Some(i) = slot {
        let p = REGISTERED[i].swap(std::ptr::null_mut(), Ordering::SeqCst);
        if !p.is_null() {
            // SAFETY: every non-null pointer in REGISTERED came from CString::into_raw.
            drop(unsafe { CString::from_raw(p) });
        }
    }
}

fn clear_registry() {
    for i in 0..REGISTERED.len() {
        unregister(Some(i));
    }
}

extern "C" fn on_signal(sig: libc::c_int) {
    for slot in &REGISTERED {
        let p = slot.load(Ordering::SeqCst);
        if !p.is_null() {
            // SAFETY: p is a valid NUL-terminated string leaked by `register`; unlink is
            // async-signal-safe.
            unsafe { libc::unlink(p) };
        }
    }
    // SAFETY: _exit is async-signal-safe.
    unsafe { libc::_exit(128 + sig) };
}

fn install_handlers() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        for sig in [libc::SIGINT, libc::SIGTERM, libc::SIGHUP] {
            // SAFETY: installs a handler that only calls async-signal-safe functions.
            unsafe { libc::signal(sig, on_signal as *const () as libc::sighandler_t) };
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("poe-tx-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d
    }

    fn put(text: &'static str) -> impl FnOnce(File) -> anyhow::Result<()> {
        move |mut f| Ok(f.write_all(text.as_bytes())?)
    }

    #[test]
    fn a_failed_rename_restores_every_file_already_moved() {
        let d = dir("rollback");
        let (a, b) = (d.join("a.mcap"), d.join("b.csv"));
        fs::write(&a, "OLD A").unwrap();
        let mut tx = Transaction::default();
        tx.stage("-o", &a, put("NEW A")).unwrap();
        tx.stage("--csv", &b, put("NEW B")).unwrap();
        // b becomes a non-empty directory after the checks: its rename must fail.
        fs::create_dir(&b).unwrap();
        fs::write(b.join("keep"), "x").unwrap();
        let e = tx.commit().unwrap_err().to_string();
        assert!(e.starts_with("--csv ") && e.contains("b.csv"), "{e}");
        assert_eq!(fs::read_to_string(&a).unwrap(), "OLD A", "the earlier output was put back");
        let mut left: Vec<_> = fs::read_dir(&d).unwrap().map(|e| e.unwrap().file_name()).collect();
        left.sort();
        assert_eq!(left, ["a.mcap", "b.csv"], "no temporary or backup file is left");
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_committed_set_replaces_all_and_leaves_nothing_beside_them() {
        let d = dir("commit");
        let (a, b) = (d.join("a"), d.join("b"));
        fs::write(&a, "OLD").unwrap();
        let mut tx = Transaction::default();
        tx.stage("-o", &a, put("NEW A")).unwrap();
        tx.stage("--csv", &b, put("NEW B")).unwrap();
        tx.commit().unwrap();
        assert_eq!(
            (fs::read_to_string(&a).unwrap(), fs::read_to_string(&b).unwrap()),
            ("NEW A".into(), "NEW B".into())
        );
        assert_eq!(fs::read_dir(&d).unwrap().count(), 2);
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_dropped_transaction_removes_its_staged_files() {
        let d = dir("drop");
        let mut tx = Transaction::default();
        tx.stage("-o", &d.join("a"), put("NEW")).unwrap();
        assert_eq!(fs::read_dir(&d).unwrap().count(), 1);
        drop(tx);
        assert_eq!(fs::read_dir(&d).unwrap().count(), 0);
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_failed_write_leaves_no_file() {
        let d = dir("fail");
        let mut tx = Transaction::default();
        let e = tx.stage("--csv", &d.join("a.csv"), |_| anyhow::bail!("disk full")).unwrap_err();
        assert_eq!(e.to_string(), "disk full");
        assert_eq!(fs::read_dir(&d).unwrap().count(), 0);
        let e = tx.stage("--csv", &d.join("no/such/dir.csv"), put("x")).unwrap_err().to_string();
        assert!(e.starts_with("--csv ") && e.contains("cannot create"), "{e}");
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn temp_names_stay_within_name_max() {
        let long = "x".repeat(255);
        let n = short_name(TEMP_PREFIX, std::ffi::OsStr::new(&long));
        assert!(n.len() <= 255 && n.to_string_lossy().starts_with(TEMP_PREFIX));
    }
}
