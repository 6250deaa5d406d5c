//! The one way flexjoint writes files (see docs/files.md).
//!
//! - A file is written into an exclusively created, randomly named temporary beside its
//!   target, synced, then renamed into place: a failure or an interrupt never leaves a
//!   half-written file, and a name planted beside the target is never followed. Temporary
//!   names fit any legal target name (at most 255 bytes).
//! - An existing regular file is replaced only with `--force`. A link, FIFO or device is
//!   refused without `--force` and, with it, written through (a link's target is replaced
//!   beside itself, a device or FIFO receives the bytes): never replaced by a regular file.
//!   A file that cannot be renamed onto (a bind-mounted file) is overwritten in place.
//! - A folder (a generated crate, a study) is staged on the destination's file system: in a
//!   sibling temporary folder when it does not exist yet (renamed into place at the end),
//!   inside it when it does (an empty mount point, or `--force`). Inside the output folder
//!   every operation is relative to the folder's descriptor and follows no link: a
//!   symbolic link there, or a manifest entry with `..`, an absolute name or a linked
//!   component, stops the command before anything is touched.
//! - The folder carries a manifest of the files flexjoint wrote there; `--force` replaces
//!   or removes only those. Moving the staged files in is journaled: a failure half-way
//!   puts back what was replaced and removes what was added.
//! - `--force` is refused for the folder the command stands in (or one containing it) and
//!   for one containing the description being read. A lock makes a concurrent writer fail.
//! - Temporaries still open when SIGINT, SIGTERM or SIGHUP arrives, or when the program
//!   panics, are removed.

use rustix::fs::{AtFlags, Mode, OFlags};
use std::collections::BTreeSet;
use std::ffi::{OsStr, OsString};
use std::fs::{self, File, OpenOptions};
use std::io::{self, Read, Write};
use std::os::fd::OwnedFd;
use std::os::unix::ffi::OsStrExt;
use std::path::{Component, Path, PathBuf};
use std::sync::Mutex;

/// The manifest of a folder flexjoint wrote: one relative path a line.
pub const MANIFEST: &str = ".flexjoint-manifest";
const TEMP_SUFFIX: &str = ".flexjoint-tmp";
const LOCK_SUFFIX: &str = ".flexjoint-lock";
/// The largest manifest read [bytes] (a generated crate's has 4 lines, a study's about 150).
pub const MAX_MANIFEST_BYTES: u64 = 1 << 20;
/// The longest file name the common file systems accept [bytes].
const NAME_MAX: usize = 255;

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
    #[error(
        "{}: is a {kind} inside the output folder; flexjoint neither writes nor removes anything through it (move it away)",
        path.display()
    )]
    InsideNotPlain { path: PathBuf, kind: &'static str },
    #[error("{}:{line}: `{entry}`: {reason}; nothing was changed (correct or delete the manifest)", manifest.display())]
    ManifestEntry {
        manifest: PathBuf,
        line: usize,
        entry: String,
        reason: String,
    },
    #[error("{}: {bytes} bytes, more than the {max} a manifest may have; nothing was changed", path.display())]
    ManifestTooLarge { path: PathBuf, bytes: u64, max: u64 },
    #[error("{}: appeared while flexjoint was writing it; nothing was written (run again)", path.display())]
    Appeared { path: PathBuf },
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

fn errno(path: &Path) -> impl FnOnce(rustix::io::Errno) -> OutputError + '_ {
    move |e| OutputError::Io {
        path: path.to_path_buf(),
        source: e.into(),
    }
}

// ---------------------------------------------------------------- clean-up on interrupt or panic

/// Temporaries to remove if the program is interrupted or panics.
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
/// Held while staged files are moved into an existing folder: an interrupt waits for it (a
/// few renames) instead of removing the staging folder that holds the replaced files.
static COMMITTING: Mutex<()> = Mutex::new(());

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

fn remove_live() {
    if let Ok(v) = LIVE.lock() {
        for p in v.iter() {
            let _ = fs::remove_dir_all(p).or_else(|_| fs::remove_file(p));
        }
    }
}

/// Installs the clean-up of live temporaries: on SIGINT/SIGTERM/SIGHUP (then exit 130) and
/// on a panic (before the default report).
pub fn install_interrupt_cleanup() {
    let _ = ctrlc::set_handler(|| {
        let _guard = COMMITTING.lock();
        remove_live();
        std::process::exit(130);
    });
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        // Never wait here: the panicking thread may be the one committing.
        if COMMITTING.try_lock().is_ok() {
            remove_live();
        }
        default(info);
    }));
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
        Ok(m) => Ok(kind_of(&m.file_type())),
    }
}

fn kind_of(t: &fs::FileType) -> Existing {
    use std::os::unix::fs::FileTypeExt;
    if t.is_file() {
        Existing::File
    } else if t.is_dir() {
        Existing::Folder
    } else if t.is_symlink() {
        Existing::Link
    } else if t.is_fifo() {
        Existing::Special("FIFO")
    } else if t.is_char_device() {
        Existing::Special("character device")
    } else if t.is_block_device() {
        Existing::Special("block device")
    } else if t.is_socket() {
        Existing::Special("socket")
    } else {
        Existing::Special("special file")
    }
}

fn kind_name(k: Existing) -> &'static str {
    match k {
        Existing::Missing => "missing file",
        Existing::File => "file",
        Existing::Folder => "folder",
        Existing::Link => "symbolic link",
        Existing::Special(s) => s,
    }
}

fn parent_of(path: &Path) -> &Path {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

fn name_of(path: &Path) -> OsString {
    path.file_name()
        .map_or_else(|| OsString::from("out"), OsStr::to_os_string)
}

/// `name` cut to at most `room` bytes (at a character boundary) for a temporary's or lock's
/// name, with a hash of the whole name when cut, so that two long names stay apart.
fn short_name(name: &OsStr, room: usize) -> String {
    let text = name.to_string_lossy();
    if text.len() <= room {
        return text.into_owned();
    }
    let hash = {
        use std::hash::{DefaultHasher, Hash, Hasher};
        let mut h = DefaultHasher::new();
        name.as_bytes().hash(&mut h);
        format!("{:08x}", h.finish() as u32)
    };
    let mut cut = room.saturating_sub(hash.len() + 1);
    while !text.is_char_boundary(cut) {
        cut -= 1;
    }
    format!("{}~{hash}", &text[..cut])
}

/// Random characters for a fresh name (std's per-process random keys, a counter and the clock).
fn random_tag() -> String {
    use std::hash::{BuildHasher, Hasher};
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let mut h = std::collections::hash_map::RandomState::new().build_hasher();
    h.write_u64(COUNTER.fetch_add(1, Ordering::Relaxed));
    h.write_u128(
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos()),
    );
    h.write_u32(std::process::id());
    let mut x = h.finish();
    const ALPHABET: &[u8] = b"abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789";
    (0..6)
        .map(|_| {
            let c = ALPHABET[(x % ALPHABET.len() as u64) as usize] as char;
            x /= ALPHABET.len() as u64;
            c
        })
        .collect()
}

/// `.NAME.XXXXXX.flexjoint-tmp`, at most 255 bytes whatever the length of NAME.
fn temp_name(target: &OsStr) -> String {
    let room = NAME_MAX - (2 + 6 + TEMP_SUFFIX.len());
    format!(".{}.{}{TEMP_SUFFIX}", short_name(target, room), random_tag())
}

// ---------------------------------------------------------------- folders by descriptor

/// An open folder: every operation below it is relative to its descriptor and follows no link.
struct Dir {
    fd: OwnedFd,
    /// For messages and for the interrupt clean-up.
    path: PathBuf,
}

const DIR_FLAGS: OFlags = OFlags::RDONLY
    .union(OFlags::DIRECTORY)
    .union(OFlags::NOFOLLOW)
    .union(OFlags::CLOEXEC);

impl Dir {
    /// Opens a folder the user named (links in the path are the user's to follow).
    fn open(path: &Path) -> Result<Self, OutputError> {
        let fd = rustix::fs::open(
            path,
            OFlags::RDONLY | OFlags::DIRECTORY | OFlags::CLOEXEC,
            Mode::empty(),
        )
        .map_err(errno(path))?;
        Ok(Dir {
            fd,
            path: path.to_path_buf(),
        })
    }

    fn kind(&self, name: &OsStr) -> Result<Existing, OutputError> {
        match rustix::fs::statat(&self.fd, name, AtFlags::SYMLINK_NOFOLLOW) {
            Ok(st) => Ok(match rustix::fs::FileType::from_raw_mode(st.st_mode) {
                rustix::fs::FileType::RegularFile => Existing::File,
                rustix::fs::FileType::Directory => Existing::Folder,
                rustix::fs::FileType::Symlink => Existing::Link,
                rustix::fs::FileType::Fifo => Existing::Special("FIFO"),
                rustix::fs::FileType::CharacterDevice => Existing::Special("character device"),
                rustix::fs::FileType::BlockDevice => Existing::Special("block device"),
                rustix::fs::FileType::Socket => Existing::Special("socket"),
                _ => Existing::Special("special file"),
            }),
            Err(rustix::io::Errno::NOENT) => Ok(Existing::Missing),
            Err(e) => Err(errno(&self.path.join(name))(e)),
        }
    }

    /// The sub-folder `name` (never through a link).
    fn sub(&self, name: &OsStr) -> Result<Dir, OutputError> {
        let path = self.path.join(name);
        match self.kind(name)? {
            Existing::Folder => {}
            Existing::Missing => {
                return Err(OutputError::Io {
                    path,
                    source: io::ErrorKind::NotFound.into(),
                });
            }
            k => {
                return Err(OutputError::InsideNotPlain {
                    path,
                    kind: kind_name(k),
                });
            }
        }
        let fd = rustix::fs::openat(&self.fd, name, DIR_FLAGS, Mode::empty()).map_err(|e| match e {
            rustix::io::Errno::LOOP | rustix::io::Errno::NOTDIR => OutputError::InsideNotPlain {
                path: path.clone(),
                kind: "symbolic link",
            },
            e => errno(&path)(e),
        })?;
        Ok(Dir { fd, path })
    }

    fn mkdir(&self, name: &OsStr) -> Result<(), OutputError> {
        rustix::fs::mkdirat(&self.fd, name, Mode::from_raw_mode(0o777)).map_err(errno(&self.path.join(name)))
    }

    /// A new sub-folder with a random name from `make_name`.
    fn mkdir_unique(&self, make_name: impl Fn() -> String) -> Result<(OsString, Dir), OutputError> {
        loop {
            let name = OsString::from(make_name());
            match rustix::fs::mkdirat(&self.fd, &name, Mode::from_raw_mode(0o777)) {
                Ok(()) => return Ok((name.clone(), self.sub(&name)?)),
                Err(rustix::io::Errno::EXIST) => continue,
                Err(e) => return Err(errno(&self.path)(e)),
            }
        }
    }

    /// Walks the folders of `rel` (all but its last component) below this one; missing ones
    /// are created when `created` is given (and recorded there), else the walk ends with
    /// `None`. A link or a file on the way is an error.
    fn walk(&self, rel: &Path, mut created: Option<&mut Vec<PathBuf>>) -> Result<Option<(Dir, OsString)>, OutputError> {
        let parts: Vec<&OsStr> = rel.iter().collect();
        let Some((last, dirs)) = parts.split_last() else {
            return Err(OutputError::Protected {
                path: rel.to_path_buf(),
                reason: "an empty path",
            });
        };
        let mut here = Dir {
            fd: self.fd.try_clone().map_err(io_err(&self.path))?,
            path: self.path.clone(),
        };
        let mut so_far = PathBuf::new();
        for part in dirs {
            so_far.push(part);
            if here.kind(part)? == Existing::Missing {
                match created.as_deref_mut() {
                    None => return Ok(None),
                    Some(list) => {
                        here.mkdir(part)?;
                        list.push(so_far.clone());
                    }
                }
            }
            here = here.sub(part)?;
        }
        Ok(Some((here, last.to_os_string())))
    }

    /// Creates the file `name` here (exclusively, never through a link) with `bytes`, synced.
    fn write_new(&self, name: &OsStr, bytes: &[u8]) -> Result<(), OutputError> {
        let path = self.path.join(name);
        let fd = rustix::fs::openat(
            &self.fd,
            name,
            OFlags::WRONLY | OFlags::CREATE | OFlags::EXCL | OFlags::NOFOLLOW | OFlags::CLOEXEC,
            Mode::from_raw_mode(0o666),
        )
        .map_err(errno(&path))?;
        let mut f = File::from(fd);
        f.write_all(bytes).and_then(|()| f.sync_all()).map_err(io_err(&path))
    }

    fn sync(&self) {
        // Makes renames durable; not every file system supports it, so best effort.
        let _ = rustix::fs::fsync(&self.fd);
    }
}

fn rename(from: &Dir, from_name: &OsStr, to: &Dir, to_name: &OsStr) -> Result<(), OutputError> {
    #[cfg(test)]
    tests::maybe_fail(&to.path.join(to_name))?;
    rustix::fs::renameat(&from.fd, from_name, &to.fd, to_name).map_err(errno(&to.path.join(to_name)))
}

/// Removes the folder `name` below `parent` and everything in it, following no link.
fn remove_tree(parent: &Dir, name: &OsStr) -> Result<(), OutputError> {
    let dir = parent.sub(name)?;
    let entries: Vec<OsString> = {
        let it = rustix::fs::Dir::read_from(&dir.fd).map_err(errno(&dir.path))?;
        let mut v = Vec::new();
        for e in it {
            let e = e.map_err(errno(&dir.path))?;
            let n = OsStr::from_bytes(e.file_name().to_bytes());
            if n != "." && n != ".." {
                v.push(n.to_os_string());
            }
        }
        v
    };
    for e in &entries {
        if dir.kind(e)? == Existing::Folder {
            remove_tree(&dir, e)?;
        } else {
            rustix::fs::unlinkat(&dir.fd, e.as_os_str(), AtFlags::empty()).map_err(errno(&dir.path.join(e)))?;
        }
    }
    rustix::fs::unlinkat(&parent.fd, name, AtFlags::REMOVEDIR).map_err(errno(&dir.path))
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
        let name = name_of(dest);
        let room = NAME_MAX - (2 + 6 + TEMP_SUFFIX.len());
        let prefix = format!(".{}.", short_name(&name, room));
        let file = temp_builder(&prefix).tempfile_in(dir).map_err(io_err(dir))?;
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
                let result = if replace {
                    // Keep the permissions of the file being replaced.
                    if let Ok(m) = fs::metadata(&dest) {
                        let _ = fs::set_permissions(&tmp, m.permissions());
                    }
                    match file.persist(&dest) {
                        Ok(_) => Ok(()),
                        // A bind-mounted file cannot be renamed onto: overwrite it in place.
                        Err(e) if cannot_rename_onto(&e.error) => overwrite_in_place(e.file, &dest),
                        Err(e) => Err(io_err(&self.target)(e.error)),
                    }
                } else {
                    file.persist_noclobber(&dest).map(|_| ()).map_err(|e| {
                        if e.error.kind() == io::ErrorKind::AlreadyExists {
                            OutputError::Exists {
                                path: self.target.clone(),
                            }
                        } else {
                            io_err(&self.target)(e.error)
                        }
                    })
                };
                unregister(&tmp);
                result?;
                if let Ok(d) = Dir::open(parent_of(&dest)) {
                    d.sync();
                }
                Ok(())
            }
        }
    }
}

/// A rename that fails because `dest` is a mount point of its own (EXDEV, EBUSY).
fn cannot_rename_onto(e: &io::Error) -> bool {
    let code = e.raw_os_error();
    code == Some(rustix::io::Errno::XDEV.raw_os_error()) || code == Some(rustix::io::Errno::BUSY.raw_os_error())
}

/// Copies the temporary's bytes over `dest` (which must stay a regular file), then drops
/// the temporary.
fn overwrite_in_place(tmp: tempfile::NamedTempFile, dest: &Path) -> Result<(), OutputError> {
    let mut src = tmp.reopen().map_err(io_err(tmp.path()))?;
    let mut out = OpenOptions::new()
        .write(true)
        .truncate(true)
        .custom_flags(libc_nofollow())
        .open(dest)
        .map_err(io_err(dest))?;
    io::copy(&mut src, &mut out)
        .and_then(|_| out.sync_all())
        .map_err(io_err(dest))?;
    Ok(())
}

use std::os::unix::fs::OpenOptionsExt;

fn libc_nofollow() -> i32 {
    OFlags::NOFOLLOW.bits() as i32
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

/// Randomly named `PREFIX XXXXXX.flexjoint-tmp`, created exclusively, with the permissions a
/// plain create gives (the umask applies), not tempfile's private 0600.
fn temp_builder(prefix: &str) -> tempfile::Builder<'_, 'static> {
    use std::os::unix::fs::PermissionsExt;
    let mut b = tempfile::Builder::new();
    b.prefix(prefix)
        .suffix(TEMP_SUFFIX)
        .permissions(fs::Permissions::from_mode(0o666));
    b
}

/// Writes a whole file through [`AtomicFile`].
pub fn write_file(target: &Path, bytes: &[u8], force: bool) -> Result<(), OutputError> {
    let mut f = AtomicFile::create(target, force)?;
    f.write_all(bytes).map_err(io_err(target))?;
    f.commit()
}

// ---------------------------------------------------------------- a folder

/// What keeps a second flexjoint command out of the folder until this one is done.
enum FolderLock {
    /// An existing folder: an exclusive lock on the folder itself (nothing is created).
    Folder { _file: File },
    /// A folder still to be made: `.NAME.flexjoint-lock` beside it, removed on drop.
    Beside { path: PathBuf, _file: File },
}

fn locked(folder: &Path, lock: PathBuf) -> OutputError {
    OutputError::Locked {
        path: folder.to_path_buf(),
        lock,
    }
}

impl FolderLock {
    fn on_folder(dir: &Dir) -> Result<Self, OutputError> {
        let file = File::from(dir.fd.try_clone().map_err(io_err(&dir.path))?);
        match file.try_lock() {
            Ok(()) => Ok(FolderLock::Folder { _file: file }),
            Err(fs::TryLockError::WouldBlock) => Err(locked(&dir.path, dir.path.clone())),
            Err(fs::TryLockError::Error(e)) => Err(io_err(&dir.path)(e)),
        }
    }

    fn beside(folder: &Path) -> Result<Self, OutputError> {
        let room = NAME_MAX - (1 + LOCK_SUFFIX.len());
        let path = parent_of(folder).join(format!(".{}{LOCK_SUFFIX}", short_name(&name_of(folder), room)));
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
                .custom_flags(libc_nofollow())
                .open(&path)
                .map_err(io_err(&path))?;
            match file.try_lock() {
                Ok(()) => {}
                Err(fs::TryLockError::WouldBlock) => return Err(locked(folder, path)),
                Err(fs::TryLockError::Error(e)) => return Err(io_err(&path)(e)),
            }
            // The holder before us may have removed the file after we opened it: then the
            // lock is on an orphan inode, and we start again.
            if same_file(&file, &path) {
                register(&path);
                return Ok(FolderLock::Beside { path, _file: file });
            }
        }
    }
}

fn same_file(file: &File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (file.metadata(), fs::metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

impl Drop for FolderLock {
    fn drop(&mut self) {
        if let FolderLock::Beside { path, .. } = self {
            unregister(path);
            let _ = fs::remove_file(&*path);
        }
    }
}

/// A relative path of only normal components (what a manifest may name).
fn is_plain_relative(p: &Path) -> bool {
    !p.as_os_str().is_empty() && p.components().all(|c| matches!(c, Component::Normal(_)))
}

/// The entries of the manifest in `dir` (none when there is none), with their lines. Every
/// entry must be a plain relative path (no `..`, no absolute path, no `.`); the manifest
/// must be a regular file of at most [`MAX_MANIFEST_BYTES`].
fn read_manifest(dir: &Dir) -> Result<Vec<(usize, PathBuf)>, OutputError> {
    let path = dir.path.join(MANIFEST);
    match dir.kind(OsStr::new(MANIFEST))? {
        Existing::Missing => return Ok(Vec::new()),
        Existing::File => {}
        k => {
            return Err(OutputError::InsideNotPlain {
                path,
                kind: kind_name(k),
            });
        }
    }
    let fd = rustix::fs::openat(
        &dir.fd,
        MANIFEST,
        OFlags::RDONLY | OFlags::NOFOLLOW | OFlags::CLOEXEC,
        Mode::empty(),
    )
    .map_err(errno(&path))?;
    let file = File::from(fd);
    let bytes = file.metadata().map_err(io_err(&path))?.len();
    if bytes > MAX_MANIFEST_BYTES {
        return Err(OutputError::ManifestTooLarge {
            path,
            bytes,
            max: MAX_MANIFEST_BYTES,
        });
    }
    let mut raw = Vec::new();
    file.take(MAX_MANIFEST_BYTES + 1)
        .read_to_end(&mut raw)
        .map_err(io_err(&path))?;
    let text = String::from_utf8_lossy(&raw);
    let mut entries = Vec::new();
    for (k, line) in text.lines().enumerate() {
        if line.starts_with('#') || line.is_empty() {
            continue;
        }
        let p = PathBuf::from(line);
        if !is_plain_relative(&p) || line.ends_with('/') || p == Path::new(MANIFEST) {
            return Err(OutputError::ManifestEntry {
                manifest: path,
                line: k + 1,
                entry: crate::console::escape(line),
                reason:
                    "not a plain relative path inside the output folder (no `..`, `.`, absolute path or trailing /)"
                        .into(),
            });
        }
        entries.push((k + 1, p));
    }
    Ok(entries)
}

/// What is in an output folder now, for `--check`: each file of `rels` that is there (at most
/// `max_bytes` bytes each, read through no link), and the files the folder's manifest lists
/// that are not among `rels` (what `--force` would remove). Nothing is written.
pub struct Present {
    /// (relative path, its bytes, or `None` when the file is missing).
    pub files: Vec<(PathBuf, Option<Vec<u8>>)>,
    /// Listed in the manifest, not produced any more.
    pub stale: Vec<PathBuf>,
}

/// Reads what [`Present`] describes from `folder` (missing folder: every file missing).
pub fn present(folder: &Path, rels: &[PathBuf], max_bytes: u64) -> Result<Present, OutputError> {
    if classify(folder)? == Existing::Missing {
        return Ok(Present {
            files: rels.iter().map(|r| (r.clone(), None)).collect(),
            stale: Vec::new(),
        });
    }
    let dir = Dir::open(folder)?;
    let mut files = Vec::new();
    for rel in rels {
        let bytes = match dir.walk(rel, None)? {
            None => None,
            Some((parent, name)) => match parent.kind(&name)? {
                Existing::Missing => None,
                Existing::File => {
                    let path = parent.path.join(&name);
                    let fd = rustix::fs::openat(
                        &parent.fd,
                        &name,
                        OFlags::RDONLY | OFlags::NOFOLLOW | OFlags::CLOEXEC,
                        Mode::empty(),
                    )
                    .map_err(errno(&path))?;
                    let mut raw = Vec::new();
                    File::from(fd)
                        .take(max_bytes + 1)
                        .read_to_end(&mut raw)
                        .map_err(io_err(&path))?;
                    Some(raw)
                }
                k => {
                    return Err(OutputError::InsideNotPlain {
                        path: parent.path.join(&name),
                        kind: kind_name(k),
                    });
                }
            },
        };
        files.push((rel.clone(), bytes));
    }
    let stale = read_manifest(&dir)?
        .into_iter()
        .map(|(_, p)| p)
        .filter(|p| !rels.contains(p))
        .collect();
    Ok(Present { files, stale })
}

fn manifest_text(files: &BTreeSet<PathBuf>) -> String {
    let mut s = String::from("# Files flexjoint wrote here; --force replaces or removes these and nothing else.\n");
    for f in files {
        s.push_str(&f.to_string_lossy());
        s.push('\n');
    }
    s
}

/// Where the staged folder goes at commit.
enum Destination {
    /// A new folder `name` in `parent`: the staging folder is renamed onto it.
    New { parent: Dir, name: OsString },
    /// An existing folder: the staging folder is inside it and its files are moved in.
    Existing(Dir),
}

/// One step of moving staged files into an existing folder, undone in reverse on failure.
enum Step {
    /// A folder created below the target.
    CreatedDir(PathBuf),
    /// A file of the target moved into the staging folder's `.old/<slot>`.
    Saved { rel: PathBuf, slot: usize },
    /// A staged file moved to `rel` in the target.
    Placed(PathBuf),
}

/// A folder of outputs being built; see the module doc. Dropped without [`OutputDir::commit`],
/// it removes its staging folder and leaves the target as it was.
pub struct OutputDir {
    target: PathBuf,
    dest: Destination,
    /// The staging folder, its name in the folder that holds it, and whether it is still there.
    stage: Dir,
    stage_name: OsString,
    live: bool,
    files: BTreeSet<PathBuf>,
    _lock: FolderLock,
}

const OLD: &str = ".old";
const NEW_MANIFEST: &str = ".manifest";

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
            let dir = Dir::open(&target)?;
            let lock = FolderLock::on_folder(&dir)?;
            let (stage_name, stage) = dir.mkdir_unique(|| format!(".flexjoint-stage.{}{TEMP_SUFFIX}", random_tag()))?;
            register(&stage.path);
            Ok(OutputDir {
                target,
                dest: Destination::Existing(dir),
                stage,
                stage_name,
                live: true,
                files: BTreeSet::new(),
                _lock: lock,
            })
        } else {
            let parent_path = parent_of(&target).to_path_buf();
            fs::create_dir_all(&parent_path).map_err(io_err(&parent_path))?;
            let lock = FolderLock::beside(&target)?;
            let parent = Dir::open(&parent_path)?;
            let name = name_of(&target);
            let (stage_name, stage) = parent.mkdir_unique(|| temp_name(&name))?;
            register(&stage.path);
            Ok(OutputDir {
                target,
                dest: Destination::New { parent, name },
                stage,
                stage_name,
                live: true,
                files: BTreeSet::new(),
                _lock: lock,
            })
        }
    }

    /// Stages one file at the relative path `rel` (plain components only).
    pub fn write(&mut self, rel: &str, bytes: &[u8]) -> Result<(), OutputError> {
        let rel = PathBuf::from(rel);
        if !is_plain_relative(&rel) || rel == Path::new(MANIFEST) || self.files.contains(&rel) {
            return Err(OutputError::Protected {
                path: rel,
                reason: "a path outside the output folder, the manifest, or a file written twice",
            });
        }
        let Some((dir, name)) = self.stage.walk(&rel, Some(&mut Vec::new()))? else {
            return Err(OutputError::Protected {
                path: rel,
                reason: "a path that cannot be staged",
            });
        };
        dir.write_new(&name, bytes)?;
        self.files.insert(rel);
        Ok(())
    }

    /// The folder written to.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Moves the staged files into place and writes the manifest.
    pub fn commit(mut self) -> Result<(), OutputError> {
        match &self.dest {
            Destination::New { parent, name } => {
                self.stage
                    .write_new(OsStr::new(MANIFEST), manifest_text(&self.files).as_bytes())?;
                rustix::fs::renameat(&parent.fd, &self.stage_name, &parent.fd, name).map_err(|e| match e {
                    rustix::io::Errno::EXIST | rustix::io::Errno::NOTEMPTY | rustix::io::Errno::NOTDIR => {
                        OutputError::Appeared {
                            path: self.target.clone(),
                        }
                    }
                    e => errno(&self.target)(e),
                })?;
                self.live = false;
                unregister(&self.stage.path);
                parent.sync();
                Ok(())
            }
            Destination::Existing(dir) => {
                let plan = self.plan(dir)?;
                let guard = COMMITTING.lock();
                let mut journal = Vec::new();
                let result = self.apply(dir, &plan, &mut journal);
                if result.is_err() {
                    self.undo(dir, &journal);
                }
                drop(guard);
                result?;
                dir.sync();
                // The staging folder now holds only the replaced and removed files.
                if remove_tree(dir, &self.stage_name).is_ok() {
                    self.live = false;
                    unregister(&self.stage.path);
                }
                Ok(())
            }
        }
    }

    /// Checks everything before anything is moved: the new files' places, and which files
    /// of the old manifest are to be removed.
    fn plan(&self, dir: &Dir) -> Result<Vec<PathBuf>, OutputError> {
        let manifest = dir.path.join(MANIFEST);
        let old = read_manifest(dir)?;
        let old_set: BTreeSet<&PathBuf> = old.iter().map(|(_, p)| p).collect();
        for rel in &self.files {
            let Some((parent, name)) = dir.walk(rel, None)? else {
                continue;
            };
            match parent.kind(&name)? {
                Existing::Missing => {}
                Existing::File if old_set.contains(rel) => {}
                Existing::File => {
                    return Err(OutputError::Foreign {
                        path: self.target.clone(),
                        file: rel.clone(),
                    });
                }
                Existing::Folder => {
                    return Err(OutputError::IsFolder {
                        path: dir.path.join(rel),
                    });
                }
                k => {
                    return Err(OutputError::InsideNotPlain {
                        path: dir.path.join(rel),
                        kind: kind_name(k),
                    });
                }
            }
        }
        let mut stale = Vec::new();
        for (line, rel) in old.iter().filter(|(_, p)| !self.files.contains(p)) {
            let entry_err = |reason: String| OutputError::ManifestEntry {
                manifest: manifest.clone(),
                line: *line,
                entry: crate::console::escape(&rel.to_string_lossy()),
                reason,
            };
            let found = match dir.walk(rel, None) {
                Ok(f) => f,
                Err(OutputError::InsideNotPlain { path, kind }) => {
                    let at = path.strip_prefix(&dir.path).unwrap_or(&path).display().to_string();
                    return Err(entry_err(format!(
                        "passes through `{}`, a {kind}; flexjoint removes only files inside the output folder, never through a link",
                        crate::console::escape(&at)
                    )));
                }
                Err(e) => return Err(e),
            };
            let Some((parent, name)) = found else { continue };
            match parent.kind(&name)? {
                Existing::Missing => {}
                Existing::File => stale.push(rel.clone()),
                k => {
                    return Err(entry_err(format!(
                        "is now a {}, not the file flexjoint wrote; flexjoint removes only that",
                        kind_name(k)
                    )));
                }
            }
        }
        Ok(stale)
    }

    fn apply(&self, dir: &Dir, stale: &[PathBuf], journal: &mut Vec<Step>) -> Result<(), OutputError> {
        self.stage.mkdir(OsStr::new(OLD))?;
        let old = self.stage.sub(OsStr::new(OLD))?;
        let mut slot = 0;
        let mut save = |rel: &Path, journal: &mut Vec<Step>| -> Result<bool, OutputError> {
            let Some((parent, name)) = dir.walk(rel, None)? else {
                return Ok(false);
            };
            if parent.kind(&name)? == Existing::Missing {
                return Ok(false);
            }
            let s = OsString::from(slot.to_string());
            rename(&parent, &name, &old, &s)?;
            journal.push(Step::Saved {
                rel: rel.to_path_buf(),
                slot,
            });
            slot += 1;
            Ok(true)
        };
        for rel in &self.files {
            let mut created = Vec::new();
            let placed = dir.walk(rel, Some(&mut created));
            journal.extend(created.into_iter().map(Step::CreatedDir));
            let Some((to, name)) = placed? else { continue };
            save(rel, journal)?;
            let Some((from, from_name)) = self.stage.walk(rel, None)? else {
                continue;
            };
            rename(&from, &from_name, &to, &name)?;
            journal.push(Step::Placed(rel.clone()));
        }
        for rel in stale {
            save(rel, journal)?;
        }
        self.stage
            .write_new(OsStr::new(NEW_MANIFEST), manifest_text(&self.files).as_bytes())?;
        save(Path::new(MANIFEST), journal)?;
        rename(&self.stage, OsStr::new(NEW_MANIFEST), dir, OsStr::new(MANIFEST))?;
        journal.push(Step::Placed(PathBuf::from(MANIFEST)));
        Ok(())
    }

    /// Puts the folder back as it was: placed files removed, saved ones returned, created
    /// folders removed (best effort: every step is a rename or unlink within one file system).
    fn undo(&self, dir: &Dir, journal: &[Step]) {
        let Ok(old) = self.stage.sub(OsStr::new(OLD)) else {
            return;
        };
        for step in journal.iter().rev() {
            match step {
                Step::Placed(rel) => {
                    if let Ok(Some((parent, name))) = dir.walk(rel, None) {
                        let _ = rustix::fs::unlinkat(&parent.fd, &name, AtFlags::empty());
                    }
                }
                Step::Saved { rel, slot } => {
                    if let Ok(Some((parent, name))) = dir.walk(rel, None) {
                        let _ = rename(&old, OsStr::new(&slot.to_string()), &parent, &name);
                    }
                }
                Step::CreatedDir(rel) => {
                    if let Ok(Some((parent, name))) = dir.walk(rel, None) {
                        let _ = rustix::fs::unlinkat(&parent.fd, &name, AtFlags::REMOVEDIR);
                    }
                }
            }
        }
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        if self.live {
            let holder = match &self.dest {
                Destination::New { parent, .. } => parent,
                Destination::Existing(dir) => dir,
            };
            let _ = remove_tree(holder, &self.stage_name);
            unregister(&self.stage.path);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::Cell;

    thread_local! {
        /// Renames left before one fails (a full disk, a vanished folder), per test thread.
        static FAIL_AFTER: Cell<Option<usize>> = const { Cell::new(None) };
    }

    pub(super) fn maybe_fail(at: &Path) -> Result<(), OutputError> {
        FAIL_AFTER.with(|f| match f.get() {
            Some(0) => {
                f.set(None);
                Err(OutputError::Io {
                    path: at.to_path_buf(),
                    source: io::Error::other("injected failure"),
                })
            }
            Some(k) => {
                f.set(Some(k - 1));
                Ok(())
            }
            None => Ok(()),
        })
    }

    fn snapshot(dir: &Path) -> Vec<(String, Option<Vec<u8>>)> {
        let mut v = Vec::new();
        fn walk(base: &Path, d: &Path, v: &mut Vec<(String, Option<Vec<u8>>)>) {
            for e in fs::read_dir(d).unwrap().flatten() {
                let p = e.path();
                let rel = p.strip_prefix(base).unwrap().display().to_string();
                if p.is_dir() {
                    v.push((rel, None));
                    walk(base, &p, v);
                } else {
                    v.push((rel, Some(fs::read(&p).unwrap())));
                }
            }
        }
        walk(dir, dir, &mut v);
        v.sort();
        v
    }

    #[test]
    fn a_failure_while_moving_in_puts_the_folder_back_at_every_step() {
        let tmp = tempfile::tempdir().unwrap();
        let target = tmp.path().join("out");
        let write_all = |force| -> Result<(), OutputError> {
            let mut d = OutputDir::create(&target, force, &[])?;
            d.write("a.txt", b"new a")?;
            d.write("figures/b.svg", b"new b")?;
            d.write("tables/c.csv", b"new c")?;
            d.commit()
        };
        // A first output, then the user's own file beside it, then a second output whose
        // old files are replaced (a.txt, figures/b.svg), added (tables/c.csv) or removed (old.txt).
        {
            let mut d = OutputDir::create(&target, false, &[]).unwrap();
            d.write("a.txt", b"old a").unwrap();
            d.write("figures/b.svg", b"old b").unwrap();
            d.write("old.txt", b"stale").unwrap();
            d.commit().unwrap();
        }
        fs::write(target.join("mine.txt"), "the user's").unwrap();
        let before = snapshot(&target);
        // 3 files + 1 stale + the manifest, each saved and placed: fewer than 12 renames.
        for k in 0..12 {
            FAIL_AFTER.with(|f| f.set(Some(k)));
            let r = write_all(true);
            FAIL_AFTER.with(|f| f.set(None));
            if r.is_ok() {
                assert!(k >= 5, "it took {k} renames");
                break;
            }
            assert_eq!(snapshot(&target), before, "after a failure at rename {k}");
            let names: Vec<String> = fs::read_dir(tmp.path())
                .unwrap()
                .flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect();
            assert_eq!(names, ["out"], "no staging folder or lock left");
        }
        let after = snapshot(&target);
        let files: Vec<&str> = after.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(
            files,
            [
                ".flexjoint-manifest",
                "a.txt",
                "figures",
                "figures/b.svg",
                "mine.txt",
                "tables",
                "tables/c.csv"
            ]
        );
        assert_eq!(fs::read(target.join("a.txt")).unwrap(), b"new a");
        assert_eq!(fs::read(target.join("mine.txt")).unwrap(), b"the user's");
    }

    #[test]
    fn a_folder_that_appears_meanwhile_is_not_replaced_and_nothing_is_left() {
        let tmp = tempfile::tempdir().unwrap();
        let target = tmp.path().join("new");
        let mut d = OutputDir::create(&target, false, &[]).unwrap();
        d.write("x.txt", b"x").unwrap();
        fs::create_dir(&target).unwrap();
        fs::write(target.join("theirs.txt"), "theirs").unwrap();
        assert!(matches!(d.commit(), Err(OutputError::Appeared { .. })));
        let names: Vec<String> = fs::read_dir(tmp.path())
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, ["new"]);
        assert_eq!(fs::read_to_string(target.join("theirs.txt")).unwrap(), "theirs");
    }

    #[test]
    fn temporary_and_lock_names_fit_any_legal_name() {
        for len in [1, 100, 232, 233, 240, 255] {
            let name = OsString::from("é".repeat(len / 2) + &"x".repeat(len % 2));
            assert!(name.len() <= NAME_MAX);
            assert!(temp_name(&name).len() <= NAME_MAX, "{len}");
            let room = NAME_MAX - (1 + LOCK_SUFFIX.len());
            assert!(short_name(&name, room).len() + 1 + LOCK_SUFFIX.len() <= NAME_MAX);
        }
        // Two long names that share a prefix keep apart.
        let a = OsString::from("a".repeat(250) + "1");
        let b = OsString::from("a".repeat(250) + "2");
        assert_ne!(short_name(&a, 200), short_name(&b, 200));
    }
}
