//! The one way flexjoint writes files.
//!
//! - A file is written into an exclusively created, randomly named temporary beside its
//!   target, synced, then renamed into place: a failure or an interrupt never leaves a
//!   half-written file, and a name planted beside the target is never followed.
//! - An existing regular file is replaced only with `--force`. A link, FIFO or device is
//!   refused without `--force` and, with it, written through (a link's target is replaced
//!   beside itself, a device or FIFO receives the bytes): never replaced by a regular file.
//! - A folder (a generated crate, a study) is staged in a sibling temporary folder and moved
//!   into place at the end. It carries a manifest of the files flexjoint wrote there;
//!   `--force` replaces or removes only those, never anything else, and is refused for the
//!   folder the command stands in (or one containing it) and for one containing the
//!   description being read. A lock beside the folder makes a concurrent writer fail.
//! - Temporaries still open when SIGINT, SIGTERM or SIGHUP arrives are removed.

use std::collections::BTreeSet;
use std::fs::{self, File, OpenOptions};
use std::io::{self, Write};
use std::path::{Component, Path, PathBuf};
use std::sync::Mutex;

/// The manifest of a folder flexjoint wrote: one relative path a line.
pub const MANIFEST: &str = ".flexjoint-manifest";
const TEMP_SUFFIX: &str = ".flexjoint-tmp";

#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("{}: exists; pass --force to replace it", path.display())]
    Exists { path: PathBuf },
    #[error("{}: is a {kind}; refused without --force (with it, flexjoint writes through it and never replaces it)", path.display())]
    NotRegular { path: PathBuf, kind: &'static str },
    #[error("{}: is a link to a missing file", path.display())]
    DanglingLink { path: PathBuf },
    #[error("{}: is a folder; give a file name", path.display())]
    IsFolder { path: PathBuf },
    #[error("{}: exists and is not a folder", path.display())]
    NotAFolder { path: PathBuf },
    #[error("{}: is not empty; pass --force to write into it (only files flexjoint wrote there are replaced)", path.display())]
    NotEmpty { path: PathBuf },
    #[error(
        "{}: `{}` is there and was not written by flexjoint (it is not in {MANIFEST}); move it away or choose another folder",
        path.display(),
        file.display()
    )]
    Foreign { path: PathBuf, file: PathBuf },
    #[error("{}: refusing to write into {reason}", path.display())]
    Protected { path: PathBuf, reason: &'static str },
    #[error("{}: another flexjoint command is writing there (it holds {})", path.display(), lock.display())]
    Locked { path: PathBuf, lock: PathBuf },
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: io::Error,
    },
}

fn io_err(path: &Path) -> impl FnOnce(io::Error) -> OutputError + '_ {
    move |source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    }
}

// ---------------------------------------------------------------- interrupt clean-up

static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn register(p: &Path) {
    if let Ok(mut v) = LIVE.lock() {
        v.push(p.to_path_buf());
    }
}

fn unregister(p: &Path) {
    if let Ok(mut v) = LIVE.lock()
        && let Some(k) = v.iter().rposition(|x| x == p)
    {
        v.swap_remove(k);
    }
}

/// Installs the SIGINT/SIGTERM/SIGHUP handler that removes live temporaries, then exits 130.
pub fn install_interrupt_cleanup() {
    let _ = ctrlc::set_handler(|| {
        if let Ok(v) = LIVE.lock() {
            for p in v.iter() {
                let _ = fs::remove_dir_all(p).or_else(|_| fs::remove_file(p));
            }
        }
        std::process::exit(130);
    });
}

// ---------------------------------------------------------------- what a path is

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Existing {
    Missing,
    File,
    Folder,
    Link,
    Special(&'static str),
}

fn classify(path: &Path) -> Result<Existing, OutputError> {
    match fs::symlink_metadata(path) {
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(Existing::Missing),
        Err(e) => Err(io_err(path)(e)),
        Ok(m) => {
            let t = m.file_type();
            Ok(if t.is_file() {
                Existing::File
            } else if t.is_dir() {
                Existing::Folder
            } else if t.is_symlink() {
                Existing::Link
            } else {
                Existing::Special(special_kind(&t))
            })
        }
    }
}

#[cfg(unix)]
fn special_kind(t: &fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if t.is_fifo() {
        "FIFO"
    } else if t.is_char_device() {
        "character device"
    } else if t.is_block_device() {
        "block device"
    } else if t.is_socket() {
        "socket"
    } else {
        "special file"
    }
}

#[cfg(not(unix))]
fn special_kind(_: &fs::FileType) -> &'static str {
    "special file"
}

fn parent_of(path: &Path) -> &Path {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

fn name_of(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into())
}

/// Randomly named `.NAME.XXXXXX.flexjoint-tmp`, created exclusively, with the permissions a
/// plain create gives (the umask applies), not tempfile's private 0600/0700.
fn temp_builder(prefix: &str, mode: u32) -> tempfile::Builder<'_, 'static> {
    let mut b = tempfile::Builder::new();
    b.prefix(prefix).suffix(TEMP_SUFFIX);
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        b.permissions(fs::Permissions::from_mode(mode));
    }
    #[cfg(not(unix))]
    let _ = mode;
    b
}

fn sync_dir(dir: &Path) {
    // Makes the rename durable; not every file system supports it, so best effort.
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

// ---------------------------------------------------------------- one file

enum Sink {
    /// A fresh temporary beside `dest`, renamed onto it at commit.
    Temp {
        file: tempfile::NamedTempFile,
        dest: PathBuf,
        replace: bool,
    },
    /// An existing FIFO or device, written through.
    Through(File),
}

/// A file being written: bytes go to a temporary until [`AtomicFile::commit`]; dropped
/// without commit (an error, a panic), it leaves nothing behind.
pub struct AtomicFile {
    target: PathBuf,
    sink: Option<Sink>,
}

impl AtomicFile {
    /// Starts writing `target`, refusing an existing one unless `force` (see the module doc).
    pub fn create(target: &Path, force: bool) -> Result<Self, OutputError> {
        let refuse = |kind| OutputError::NotRegular {
            path: target.to_path_buf(),
            kind,
        };
        let sink = match classify(target)? {
            Existing::Missing => Self::temp(target, false)?,
            Existing::File if force => Self::temp(target, true)?,
            Existing::File => return Err(OutputError::Exists { path: target.into() }),
            Existing::Folder => return Err(OutputError::IsFolder { path: target.into() }),
            Existing::Link if !force => return Err(refuse("symbolic link")),
            Existing::Special(kind) if !force => return Err(refuse(kind)),
            Existing::Link => {
                let resolved = fs::canonicalize(target).map_err(|_| OutputError::DanglingLink {
                    path: target.to_path_buf(),
                })?;
                match classify(&resolved)? {
                    Existing::File => Self::temp(&resolved, true)?,
                    Existing::Folder => return Err(OutputError::IsFolder { path: target.into() }),
                    _ => Self::through(&resolved)?,
                }
            }
            Existing::Special(_) => Self::through(target)?,
        };
        Ok(AtomicFile {
            target: target.to_path_buf(),
            sink: Some(sink),
        })
    }

    fn temp(dest: &Path, replace: bool) -> Result<Sink, OutputError> {
        let dir = parent_of(dest);
        fs::create_dir_all(dir).map_err(io_err(dir))?;
        let prefix = format!(".{}.", name_of(dest));
        let file = temp_builder(&prefix, 0o666).tempfile_in(dir).map_err(io_err(dir))?;
        register(file.path());
        Ok(Sink::Temp {
            file,
            dest: dest.to_path_buf(),
            replace,
        })
    }

    fn through(dest: &Path) -> Result<Sink, OutputError> {
        let f = OpenOptions::new().write(true).open(dest).map_err(io_err(dest))?;
        Ok(Sink::Through(f))
    }

    /// Finishes the file: sync, then rename into place (or flush a device).
    pub fn commit(mut self) -> Result<(), OutputError> {
        match self.sink.take() {
            None => Ok(()),
            Some(Sink::Through(mut f)) => f.flush().map_err(io_err(&self.target)),
            Some(Sink::Temp { file, dest, replace }) => {
                let tmp = file.path().to_path_buf();
                file.as_file().sync_all().map_err(io_err(&tmp))?;
                if replace {
                    // Keep the permissions of the file being replaced.
                    if let Ok(m) = fs::metadata(&dest) {
                        let _ = fs::set_permissions(&tmp, m.permissions());
                    }
                    file.persist(&dest).map_err(|e| io_err(&self.target)(e.error))?;
                } else {
                    file.persist_noclobber(&dest).map_err(|e| {
                        if e.error.kind() == io::ErrorKind::AlreadyExists {
                            OutputError::Exists {
                                path: self.target.clone(),
                            }
                        } else {
                            io_err(&self.target)(e.error)
                        }
                    })?;
                }
                unregister(&tmp);
                sync_dir(parent_of(&dest));
                Ok(())
            }
        }
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match &mut self.sink {
            Some(Sink::Temp { file, .. }) => file.write(buf),
            Some(Sink::Through(f)) => f.write(buf),
            None => Err(io::Error::other("file already committed")),
        }
    }
    fn flush(&mut self) -> io::Result<()> {
        match &mut self.sink {
            Some(Sink::Temp { file, .. }) => file.flush(),
            Some(Sink::Through(f)) => f.flush(),
            None => Ok(()),
        }
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if let Some(Sink::Temp { file, .. }) = &self.sink {
            unregister(file.path());
        }
    }
}

/// Writes a whole file through [`AtomicFile`].
pub fn write_file(target: &Path, bytes: &[u8], force: bool) -> Result<(), OutputError> {
    let mut f = AtomicFile::create(target, force)?;
    f.write_all(bytes).map_err(io_err(target))?;
    f.commit()
}

// ---------------------------------------------------------------- a folder

/// An exclusive lock beside a folder, `.NAME.flexjoint-lock`, released (and removed) on drop.
struct FolderLock {
    path: PathBuf,
    _file: File,
}

impl FolderLock {
    fn acquire(folder: &Path) -> Result<Self, OutputError> {
        let path = parent_of(folder).join(format!(".{}.flexjoint-lock", name_of(folder)));
        loop {
            if !matches!(classify(&path)?, Existing::Missing | Existing::File) {
                return Err(OutputError::NotRegular {
                    path,
                    kind: "non-regular lock file",
                });
            }
            let file = OpenOptions::new()
                .create(true)
                .truncate(false)
                .write(true)
                .open(&path)
                .map_err(io_err(&path))?;
            match file.try_lock() {
                Ok(()) => {}
                Err(fs::TryLockError::WouldBlock) => {
                    return Err(OutputError::Locked {
                        path: folder.to_path_buf(),
                        lock: path,
                    });
                }
                Err(fs::TryLockError::Error(e)) => return Err(io_err(&path)(e)),
            }
            // The holder before us may have removed the file after we opened it: then the
            // lock is on an orphan inode, and we start again.
            if same_file(&file, &path) {
                register(&path);
                return Ok(FolderLock { path, _file: file });
            }
        }
    }
}

#[cfg(unix)]
fn same_file(file: &File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (file.metadata(), fs::metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_file(_: &File, _: &Path) -> bool {
    true
}

impl Drop for FolderLock {
    fn drop(&mut self) {
        unregister(&self.path);
        let _ = fs::remove_file(&self.path);
    }
}

/// A relative path of only normal components (what a manifest may name).
fn is_plain_relative(p: &Path) -> bool {
    !p.as_os_str().is_empty() && p.components().all(|c| matches!(c, Component::Normal(_)))
}

/// The files a manifest lists; entries that are not plain relative paths are not trusted.
fn read_manifest(folder: &Path) -> BTreeSet<PathBuf> {
    let path = folder.join(MANIFEST);
    if classify(&path).ok() != Some(Existing::File) {
        return BTreeSet::new();
    }
    fs::read_to_string(&path)
        .unwrap_or_default()
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(PathBuf::from)
        .filter(|p| is_plain_relative(p))
        .collect()
}

fn manifest_text(files: &BTreeSet<PathBuf>) -> String {
    let mut s = String::from("# Files flexjoint wrote here; --force replaces or removes these and nothing else.\n");
    for f in files {
        s.push_str(&f.to_string_lossy());
        s.push('\n');
    }
    s
}

/// A folder of outputs being built; see the module doc. Dropped without [`OutputDir::commit`],
/// it removes its staging folder and leaves the target as it was.
pub struct OutputDir {
    target: PathBuf,
    existed: bool,
    stage: Option<tempfile::TempDir>,
    files: BTreeSet<PathBuf>,
    _lock: FolderLock,
}

impl OutputDir {
    /// Checks `target` and starts staging. `protect` lists folders that must not be written
    /// into (the description being read).
    pub fn create(target: &Path, force: bool, protect: &[&Path]) -> Result<Self, OutputError> {
        let mut target = target.to_path_buf();
        let existed = match classify(&target)? {
            Existing::Missing => false,
            Existing::Folder => true,
            Existing::Link if !force => {
                return Err(OutputError::NotRegular {
                    path: target,
                    kind: "symbolic link",
                });
            }
            Existing::Link => {
                target = fs::canonicalize(&target).map_err(|_| OutputError::DanglingLink { path: target.clone() })?;
                if classify(&target)? != Existing::Folder {
                    return Err(OutputError::NotAFolder { path: target });
                }
                true
            }
            _ => return Err(OutputError::NotAFolder { path: target }),
        };
        if existed {
            let empty = fs::read_dir(&target).map_err(io_err(&target))?.next().is_none();
            let here = fs::canonicalize(&target).map_err(io_err(&target))?;
            let cwd = std::env::current_dir().ok().and_then(|d| fs::canonicalize(d).ok());
            if !empty && cwd.is_some_and(|c| c.starts_with(&here)) {
                return Err(OutputError::Protected {
                    path: target,
                    reason: "the current folder or one that contains it (choose a new folder)",
                });
            }
            for p in protect {
                if fs::canonicalize(p).is_ok_and(|p| p.starts_with(&here)) {
                    return Err(OutputError::Protected {
                        path: target,
                        reason: "a folder holding the robot description being read",
                    });
                }
            }
            if !empty && !force {
                return Err(OutputError::NotEmpty { path: target });
            }
        }
        let parent = parent_of(&target).to_path_buf();
        fs::create_dir_all(&parent).map_err(io_err(&parent))?;
        let lock = FolderLock::acquire(&target)?;
        let prefix = format!(".{}.", name_of(&target));
        let stage = temp_builder(&prefix, 0o777)
            .tempdir_in(&parent)
            .map_err(io_err(&parent))?;
        register(stage.path());
        Ok(OutputDir {
            target,
            existed,
            stage: Some(stage),
            files: BTreeSet::new(),
            _lock: lock,
        })
    }

    fn stage_root(&self) -> &Path {
        self.stage.as_ref().map_or(Path::new("."), |s| s.path())
    }

    /// Where `rel` is staged (registered as one of the outputs).
    fn stage_path(&mut self, rel: &str) -> Result<PathBuf, OutputError> {
        let rel = PathBuf::from(rel);
        if !is_plain_relative(&rel) || rel == Path::new(MANIFEST) {
            return Err(OutputError::Protected {
                path: rel,
                reason: "a path outside the output folder",
            });
        }
        let p = self.stage_root().join(&rel);
        let dir = parent_of(&p);
        fs::create_dir_all(dir).map_err(io_err(dir))?;
        self.files.insert(rel);
        Ok(p)
    }

    /// Stages one file.
    pub fn write(&mut self, rel: &str, bytes: &[u8]) -> Result<(), OutputError> {
        let p = self.stage_path(rel)?;
        let mut f = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&p)
            .map_err(io_err(&p))?;
        f.write_all(bytes).and_then(|()| f.sync_all()).map_err(io_err(&p))
    }

    /// The folder written to.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Moves the staged files into place and writes the manifest.
    pub fn commit(mut self) -> Result<(), OutputError> {
        let Some(stage) = self.stage.take() else { return Ok(()) };
        let stage_path = stage.path().to_path_buf();
        let result = if self.existed {
            self.commit_into_existing(&stage_path)
        } else {
            fs::write(stage_path.join(MANIFEST), manifest_text(&self.files))
                .map_err(io_err(&stage_path))
                .and_then(|()| fs::rename(&stage_path, &self.target).map_err(io_err(&self.target)))
        };
        if result.is_ok() {
            // Renamed away (or emptied): nothing left to clean.
            let _ = stage.keep();
            let _ = fs::remove_dir_all(&stage_path);
            sync_dir(parent_of(&self.target));
        }
        unregister(&stage_path);
        result
    }

    fn commit_into_existing(&self, stage: &Path) -> Result<(), OutputError> {
        let old = read_manifest(&self.target);
        // Check everything before moving anything.
        for rel in &self.files {
            let dest = self.target.join(rel);
            match classify(&dest)? {
                Existing::Missing => {}
                Existing::File if old.contains(rel) => {}
                Existing::File => {
                    return Err(OutputError::Foreign {
                        path: self.target.clone(),
                        file: rel.clone(),
                    });
                }
                Existing::Folder => return Err(OutputError::IsFolder { path: dest }),
                Existing::Link => {
                    return Err(OutputError::NotRegular {
                        path: dest,
                        kind: "symbolic link",
                    });
                }
                Existing::Special(kind) => return Err(OutputError::NotRegular { path: dest, kind }),
            }
        }
        for rel in &self.files {
            let dest = self.target.join(rel);
            let dir = parent_of(&dest);
            fs::create_dir_all(dir).map_err(io_err(dir))?;
            fs::rename(stage.join(rel), &dest).map_err(io_err(&dest))?;
        }
        for stale in old.difference(&self.files) {
            let p = self.target.join(stale);
            if classify(&p)? == Existing::File {
                fs::remove_file(&p).map_err(io_err(&p))?;
            }
        }
        write_file(&self.target.join(MANIFEST), manifest_text(&self.files).as_bytes(), true)
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        if let Some(s) = &self.stage {
            unregister(s.path());
        }
    }
}
