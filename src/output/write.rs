//! Writing output files whole or not at all.
//!
//! Every file the program writes goes to a temporary file in the same folder first, is flushed
//! to disk, then renamed over the target: a crash or a full disk never leaves a half-written
//! report, and an existing file is replaced only by a complete one, with its permissions. A
//! symbolic link is written through to its target; a device or a pipe is written into, never
//! replaced. An output folder is held for the run that writes into it ([`claim_dir`]): a
//! second run into it is refused, so the files of two runs never mix.
//!
//! A set of files that belong together (a sweep's CSV and its plots) is written by
//! [`write_set`]: every file is staged as a temporary file first, and only when all of them are
//! on disk are they renamed into place, so a full disk leaves the previous set, not half of a
//! new one. Temporary files are registered while they exist: SIGINT or SIGTERM removes them
//! before the program exits ([`remove_temporaries_on_signal`]).

use std::io::Write;
use std::path::Path;

use anyhow::Context;

/// An output folder held by this run ([`claim_dir`]); the hold ends with the value, or with
/// the process however it ends (the lock is the kernel's).
#[derive(Debug)]
pub struct Claim {
    _dir: std::fs::File,
    /// The folder, when this run created it: removed again if the run leaves it empty.
    created: Option<std::path::PathBuf>,
}

impl Drop for Claim {
    fn drop(&mut self) {
        if let Some(dir) = &self.created {
            // Fails, harmlessly, unless the folder is still empty (a run that failed).
            let _ = std::fs::remove_dir(dir);
        }
    }
}

/// Creates the output folder `dir` if missing and holds it for this run: a second run that
/// asks for the same folder while this one writes is refused with a clear line, rather than
/// mixing its files with this run's.
pub fn claim_dir(dir: &Path) -> anyhow::Result<Claim> {
    let existed = dir.exists();
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let file =
        std::fs::File::open(dir).with_context(|| format!("cannot open {}", dir.display()))?;
    let created = (!existed).then(|| dir.to_path_buf());
    let claim = Claim {
        _dir: file,
        created,
    };
    lock(&claim._dir, dir, "--out-dir")?;
    Ok(claim)
}

/// Holds the open file `file` (at `path`) for as long as it stays open: a second run that
/// asks for it is refused.
pub fn lock_file(file: &std::fs::File, path: &Path) -> anyhow::Result<()> {
    lock(file, path, "shard")
}

fn lock(file: &std::fs::File, path: &Path, other: &str) -> anyhow::Result<()> {
    #[cfg(target_os = "linux")]
    {
        use std::os::fd::AsRawFd;
        // SAFETY: flock takes the descriptor of a file open for the whole call, and no memory.
        let r = unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) };
        if r != 0 && std::io::Error::last_os_error().kind() == std::io::ErrorKind::WouldBlock {
            anyhow::bail!(
                "another hcr-explorer run is writing into {}: wait for it to finish, or choose \
                 another {other}",
                path.display()
            );
        }
        // Another failure (a file system without locks) leaves the run unguarded, not refused.
    }
    #[cfg(not(target_os = "linux"))]
    let _ = (file, path, other);
    Ok(())
}

/// The text a CSV writer into memory holds (its buffer flushed).
pub fn csv_text(w: csv::Writer<Vec<u8>>) -> Result<String, csv::Error> {
    let bytes = w
        .into_inner()
        .map_err(|e| csv::Error::from(e.into_error()))?;
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}

/// The longest file name the temporary name may take, bytes (the usual file-system limit).
const NAME_MAX: usize = 255;

/// Writes `bytes` to `path` atomically (temporary file, fsync, rename).
///
/// What is at `path` stays the user's: a symbolic link is written through (its target
/// replaced, the link kept); an existing file's permissions are kept; a device or a pipe
/// (`/dev/stdout`, a FIFO) is written into, never replaced; a folder is refused.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    stage(path, bytes)?.commit()
}

/// Writes the files `(path, bytes)` as one set: each is staged as [`write_atomic`] stages it,
/// and only when every one is whole on disk are they renamed into place, in order. If any
/// fails to stage (a full disk, a refused target), none is renamed and the staged ones are
/// removed: the folder keeps what it had.
pub fn write_set(files: &[(std::path::PathBuf, Vec<u8>)]) -> anyhow::Result<()> {
    let staged = files
        .iter()
        .map(|(path, bytes)| stage(path, bytes))
        .collect::<anyhow::Result<Vec<_>>>()?;
    // A signal waits for the renames to finish: the set appears whole.
    let _committing = COMMITTING.lock();
    for s in staged {
        s.commit()?;
    }
    Ok(())
}

/// Held while a set's files are renamed into place: a signal waits for it.
static COMMITTING: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// A file written to its temporary name and flushed, waiting to be renamed over its target
/// ([`Staged::commit`]); dropped uncommitted, the temporary file is removed.
#[derive(Debug)]
pub struct Staged {
    /// The temporary file (None once committed, or for a device written into directly).
    tmp: Option<std::path::PathBuf>,
    /// Where it goes.
    target: std::path::PathBuf,
    /// The name the user gave, for messages.
    shown: std::path::PathBuf,
    /// A device or a pipe: written into at commit, not replaced.
    direct: Option<Vec<u8>>,
}

impl Staged {
    /// Renames the staged file over its target (or writes the device).
    pub fn commit(mut self) -> anyhow::Result<()> {
        let cannot = format!("cannot write {}", self.shown.display());
        if let Some(bytes) = self.direct.take() {
            let mut f = std::fs::OpenOptions::new()
                .write(true)
                .open(&self.target)
                .context(cannot.clone())?;
            return f.write_all(&bytes).context(cannot);
        }
        if let Some(tmp) = self.tmp.take() {
            let renamed = std::fs::rename(&tmp, &self.target);
            unregister(&tmp);
            if let Err(e) = renamed {
                let _ = std::fs::remove_file(&tmp);
                return Err(e).context(cannot);
            }
        }
        Ok(())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if let Some(tmp) = self.tmp.take() {
            let _ = std::fs::remove_file(&tmp);
            unregister(&tmp);
        }
    }
}

/// The temporary files that exist now, removed by a signal ([`remove_temporaries_on_signal`]).
static TEMPORARIES: std::sync::Mutex<Vec<std::path::PathBuf>> = std::sync::Mutex::new(Vec::new());

fn register(tmp: &Path) {
    if let Ok(mut list) = TEMPORARIES.lock() {
        list.push(tmp.to_path_buf());
    }
}

fn unregister(tmp: &Path) {
    if let Ok(mut list) = TEMPORARIES.lock() {
        list.retain(|p| p != tmp);
    }
}

/// On SIGINT (Ctrl-C) or SIGTERM: removes every temporary file this process has open for
/// writing, then exits with 130 (SIGINT's conventional status). Installed once, at start-up, by
/// the command line and the explorer; a file already renamed into place stays, whole.
pub fn remove_temporaries_on_signal() {
    let installed = ctrlc::set_handler(|| {
        // A set being renamed into place finishes first; both locks are held until the exit,
        // so no new temporary file is registered (or created) after.
        let _committing = COMMITTING.lock();
        let list = TEMPORARIES.lock();
        if let Ok(list) = &list {
            for p in list.iter() {
                let _ = std::fs::remove_file(p);
            }
        }
        // A closed stderr has nowhere to say it: the exit status still does.
        let _ = writeln!(
            std::io::stderr(),
            "interrupted: no output was left half written"
        );
        std::process::exit(130);
    });
    // A handler already set (a test harness, an embedding program) keeps its own behaviour.
    let _ = installed;
}

/// Stages `bytes` for `path`: what [`write_atomic`] does before its rename.
pub fn stage(path: &Path, bytes: &[u8]) -> anyhow::Result<Staged> {
    let cannot = || format!("cannot write {}", path.display());
    let mut target = path.to_path_buf();
    if std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_symlink()) {
        target = std::fs::canonicalize(path).with_context(|| {
            format!(
                "cannot write {}: it is a symbolic link to a missing file",
                path.display()
            )
        })?;
    }
    let existing = std::fs::metadata(&target).ok();
    if let Some(m) = &existing {
        if m.is_dir() {
            anyhow::bail!("cannot write {}: it is a folder", path.display());
        }
        if !m.is_file() {
            // A device or a pipe: written into, not replaced (nothing to make atomic).
            return Ok(Staged {
                tmp: None,
                target,
                shown: path.to_path_buf(),
                direct: Some(bytes.to_vec()),
            });
        }
    }
    let dir = match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => Path::new(".").to_path_buf(),
    };
    let name = target
        .file_name()
        .with_context(|| format!("{} is not a file name", path.display()))?
        .to_string_lossy()
        .into_owned();
    let tmp = dir.join(temporary_name(&name, std::process::id()));
    // Registered before it exists, so that a signal at any moment finds it.
    register(&tmp);
    let result = (|| -> std::io::Result<()> {
        let create = || {
            std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&tmp)
        };
        let mut f = match create() {
            // Left by a run of the same process id that was killed: ours to replace.
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                std::fs::remove_file(&tmp)?;
                create()?
            }
            other => other?,
        };
        f.write_all(bytes)?;
        f.sync_all()?;
        if let Some(m) = &existing {
            std::fs::set_permissions(&tmp, m.permissions())?;
        }
        Ok(())
    })();
    let staged = Staged {
        tmp: Some(tmp),
        target,
        shown: path.to_path_buf(),
        direct: None,
    };
    // On failure the drop removes the temporary file.
    result.with_context(cannot)?;
    Ok(staged)
}

/// The temporary name for `name` in process `pid`: hidden, beside it, within [`NAME_MAX`]
/// bytes (a long name is shortened at a character boundary).
fn temporary_name(name: &str, pid: u32) -> String {
    let suffix = format!(".{pid}.tmp");
    let room = NAME_MAX - 1 - suffix.len();
    let mut end = name.len().min(room);
    while !name.is_char_boundary(end) {
        end -= 1;
    }
    format!(".{}{suffix}", &name[..end])
}

#[cfg(all(test, unix))]
mod tests {
    use super::*;

    fn dir(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("hcr-write-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).expect("temp dir");
        d
    }

    #[test]
    fn a_file_is_replaced_whole_with_its_permissions() {
        use std::os::unix::fs::PermissionsExt;
        let d = dir("perm");
        let f = d.join("out.csv");
        std::fs::write(&f, "old").expect("write");
        std::fs::set_permissions(&f, std::fs::Permissions::from_mode(0o600)).expect("chmod");
        write_atomic(&f, b"new").expect("write_atomic");
        assert_eq!(std::fs::read_to_string(&f).expect("read"), "new");
        let mode = std::fs::metadata(&f).expect("meta").permissions().mode() & 0o777;
        assert_eq!(mode, 0o600);
        // No temporary file left beside it.
        assert_eq!(std::fs::read_dir(&d).expect("dir").count(), 1);
    }

    #[test]
    fn a_set_appears_whole_or_not_at_all() {
        let d = dir("set");
        let (a, b) = (d.join("a.csv"), d.join("b.png"));
        std::fs::write(&a, "old a").expect("write");
        // The second file cannot be staged (its name is a folder): nothing of the set appears,
        // the old file stays, and no temporary file is left.
        std::fs::create_dir_all(&b).expect("mkdir");
        let set = vec![
            (a.clone(), b"new a".to_vec()),
            (b.clone(), b"new b".to_vec()),
        ];
        assert!(write_set(&set).is_err());
        assert_eq!(std::fs::read_to_string(&a).expect("read"), "old a");
        assert_eq!(std::fs::read_dir(&d).expect("dir").count(), 2);
        // Once it can be, both appear.
        std::fs::remove_dir(&b).expect("rmdir");
        write_set(&set).expect("write_set");
        assert_eq!(std::fs::read_to_string(&a).expect("read"), "new a");
        assert_eq!(std::fs::read_to_string(&b).expect("read"), "new b");
        assert_eq!(std::fs::read_dir(&d).expect("dir").count(), 2);
    }

    #[test]
    fn a_link_is_written_through_and_kept() {
        let d = dir("link");
        let target = d.join("real.csv");
        std::fs::write(&target, "old").expect("write");
        let link = d.join("link.csv");
        std::os::unix::fs::symlink(&target, &link).expect("symlink");
        write_atomic(&link, b"new").expect("write_atomic");
        assert!(std::fs::symlink_metadata(&link)
            .expect("meta")
            .file_type()
            .is_symlink());
        assert_eq!(std::fs::read_to_string(&target).expect("read"), "new");
        // A link to nothing is refused with its reason.
        let dangling = d.join("dangling.csv");
        std::os::unix::fs::symlink(d.join("missing/x.csv"), &dangling).expect("symlink");
        let e = write_atomic(&dangling, b"x").expect_err("refused");
        assert!(format!("{e:#}").contains("symbolic link"), "{e:#}");
    }

    #[test]
    fn a_device_is_written_into_and_a_folder_refused() {
        use std::os::unix::fs::FileTypeExt;
        write_atomic(Path::new("/dev/null"), b"x").expect("into /dev/null");
        assert!(std::fs::metadata("/dev/null")
            .expect("meta")
            .file_type()
            .is_char_device());
        let d = dir("folder");
        let e = write_atomic(&d, b"x").expect_err("a folder");
        assert!(format!("{e:#}").contains("folder"), "{e:#}");
    }

    #[test]
    fn a_stale_temporary_file_does_not_block_the_write() {
        let d = dir("stale");
        let f = d.join("out.csv");
        std::fs::write(
            d.join(temporary_name("out.csv", std::process::id())),
            "stale",
        )
        .expect("stale");
        write_atomic(&f, b"new").expect("write_atomic");
        assert_eq!(std::fs::read_to_string(&f).expect("read"), "new");
        assert_eq!(std::fs::read_dir(&d).expect("dir").count(), 1);
    }

    #[test]
    fn a_long_name_fits_its_temporary_name() {
        let d = dir("long");
        let name = "é".repeat(100) + &"a".repeat(54); // 254 bytes
        assert_eq!(name.len(), 254);
        let f = d.join(&name);
        write_atomic(&f, b"x").expect("write_atomic");
        assert_eq!(std::fs::read(&f).expect("read"), b"x");
        let t = temporary_name(&name, u32::MAX);
        assert!(t.len() <= NAME_MAX, "{}", t.len());
    }
}
