//! Files the tool writes, written so that nothing is lost and nothing lands where it
//! should not.
//!
//! - [`AtomicFile`]: a file written whole or not at all. It is written under a unique
//!   temporary name in the destination's folder (created with `O_EXCL` and
//!   `O_NOFOLLOW`, so never through a link), flushed and synced, and renamed into place
//!   on [`AtomicFile::commit`]; dropped without a commit it is removed. A failed write
//!   leaves the earlier file untouched and no empty file; a symlink at the destination
//!   is replaced, its target never written.
//! - [`Inputs`]: the files a command reads, by device and inode (through links), so an
//!   output that is one of them is refused ([`Error::SameAsInput`], a usage error).
//! - [`OutputFolder`]: the `--out` folder of a command that writes one folder per
//!   session. It turns a session's name into a safe folder name (no `..`, no
//!   separators, no control characters, not empty, a suffix on a collision) and stages
//!   each session folder in a hidden temporary folder inside it, swapped into place as
//!   one ([`StagedFolder::commit`]): two runs into one folder never mix their files.
//! - [`create_new_file`]: a file that must not exist yet, opened without following a
//!   link, for outputs streamed in place (a crash-safe capture).

use crate::terminal::{escape, shown_path};
use std::collections::BTreeSet;
use std::fs::{File, OpenOptions};
use std::io::{self, Write};
use std::path::{Component, Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Why an output could not be written.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// An I/O operation on an output failed.
    #[error("{action} `{}`", shown_path(path))]
    Io {
        /// What was being done (`creating`, `writing`, `renaming into`).
        action: &'static str,
        /// The path it was done to.
        path: PathBuf,
        /// The I/O error.
        source: io::Error,
    },
    /// The output is one of the command's inputs (the same device and inode).
    #[error(
        "the output `{}` is the input `{}`: writing it would destroy what is being read\nhint: choose another output path",
        shown_path(output),
        shown_path(input)
    )]
    SameAsInput {
        /// The output as given.
        output: PathBuf,
        /// The input it is, as given.
        input: PathBuf,
    },
    /// An input lies inside an output folder that would be replaced.
    #[error(
        "the output folder `{}` holds the input `{}`: replacing the folder would delete it\nhint: move the input out of `{}` or choose another `--out`",
        shown_path(folder),
        shown_path(input),
        shown_path(folder)
    )]
    InputInsideOutput {
        /// The folder to be replaced.
        folder: PathBuf,
        /// The input inside it.
        input: PathBuf,
    },
    /// A file name handed to an output folder is not one plain name.
    #[error(
        "`{}` is not a plain file name inside `{}`",
        escape(name),
        shown_path(folder)
    )]
    NotInside {
        /// The name asked for.
        name: String,
        /// The folder it must stay in.
        folder: PathBuf,
    },
    /// A session folder's place holds a file.
    #[error("`{}` is a file, not a session folder: not replaced\nhint: move it or choose another `--out`", shown_path(path))]
    NotAFolder {
        /// The file.
        path: PathBuf,
    },
    /// A file that must be new exists already.
    #[error(
        "`{}` exists already\nhint: choose another name or remove it first",
        shown_path(path)
    )]
    Exists {
        /// The file.
        path: PathBuf,
    },
}

impl Error {
    /// The user asked for something that cannot be done (an output over an input, an
    /// existing file that must be new): a usage error, exit code 2.
    pub fn is_usage(&self) -> bool {
        matches!(
            self,
            Error::SameAsInput { .. }
                | Error::InputInsideOutput { .. }
                | Error::Exists { .. }
                | Error::NotAFolder { .. }
        )
    }

    fn io<'a>(action: &'static str, path: &'a Path) -> impl FnOnce(io::Error) -> Error + 'a {
        move |source| Error::Io {
            action,
            path: path.to_path_buf(),
            source,
        }
    }
}

/// A result with [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

/// A number unique within the process, for temporary names.
fn unique() -> String {
    static NEXT: AtomicU64 = AtomicU64::new(0);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    format!(
        "{}-{}-{nanos:x}",
        std::process::id(),
        NEXT.fetch_add(1, Ordering::Relaxed)
    )
}

/// The folder a path's file sits in (`.` for a bare name).
fn parent_of(path: &Path) -> &Path {
    match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent,
        _ => Path::new("."),
    }
}

/// Options for a file that must be new and is never opened through a link.
fn new_file_options() -> OpenOptions {
    let mut options = OpenOptions::new();
    options.write(true).create_new(true);
    #[cfg(target_os = "linux")]
    {
        use std::os::unix::fs::OpenOptionsExt as _;
        options.custom_flags(libc::O_NOFOLLOW | libc::O_CLOEXEC);
    }
    options
}

/// Creates `path`, which must not exist (a symlink there counts as existing and is not
/// followed): for outputs written in place, such as a capture whose closed chunks must
/// stay readable if the process dies.
pub fn create_new_file(path: &Path) -> Result<File> {
    new_file_options().open(path).map_err(|source| {
        if source.kind() == io::ErrorKind::AlreadyExists {
            Error::Exists {
                path: path.to_path_buf(),
            }
        } else {
            Error::Io {
                action: "creating",
                path: path.to_path_buf(),
                source,
            }
        }
    })
}

/// A file written under a temporary name beside its destination and renamed into place
/// when complete (see the module docs).
#[derive(Debug)]
pub struct AtomicFile {
    destination: PathBuf,
    temporary: PathBuf,
    file: File,
}

impl AtomicFile {
    /// Creates the temporary file in `destination`'s folder (which must exist).
    pub fn create(destination: &Path) -> Result<AtomicFile> {
        let (Some(stem), extension) = (destination.file_stem(), destination.extension()) else {
            return Err(Error::NotInside {
                name: destination.display().to_string(),
                folder: parent_of(destination).to_path_buf(),
            });
        };
        // Hidden, named after the destination so a leftover says what it was, and with
        // its extension, which path-based writers (plotters) take the format from.
        let extension = extension.map_or_else(String::new, |e| format!(".{}", e.to_string_lossy()));
        let temporary = parent_of(destination).join(format!(
            ".{}.tmp-{}{extension}",
            stem.to_string_lossy(),
            unique()
        ));
        let file = new_file_options()
            .open(&temporary)
            .map_err(Error::io("creating", destination))?;
        Ok(AtomicFile {
            destination: destination.to_path_buf(),
            temporary,
            file,
        })
    }

    /// The temporary file's path, for writers that insist on opening a path themselves
    /// (plotters): they write there and [`commit`](Self::commit) moves it into place.
    pub fn temporary_path(&self) -> &Path {
        &self.temporary
    }

    /// The path the file goes to on commit.
    pub fn destination(&self) -> &Path {
        &self.destination
    }

    /// A second handle on the temporary file, for writers that want to own one.
    pub fn handle(&self) -> Result<File> {
        self.file
            .try_clone()
            .map_err(Error::io("writing", &self.destination))
    }

    /// Syncs the file and renames it over the destination (a symlink there is replaced,
    /// not followed).
    pub fn commit(mut self) -> Result<()> {
        // The same inode a path-based writer wrote through the temporary path.
        self.file
            .sync_all()
            .map_err(Error::io("writing", &self.destination))?;
        std::fs::rename(&self.temporary, &self.destination)
            .map_err(Error::io("renaming into", &self.destination))?;
        // The rename is done: nothing left to clean up.
        self.temporary = PathBuf::new();
        sync_folder(parent_of(&self.destination));
        Ok(())
    }

    /// Writes a whole file: `write` fills it, then it is committed.
    pub fn write_with(
        destination: &Path,
        write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
    ) -> Result<()> {
        let mut file = AtomicFile::create(destination)?;
        {
            let mut buffered = io::BufWriter::new(&mut file);
            write(&mut buffered)
                .and_then(|()| buffered.flush())
                .map_err(Error::io("writing", destination))?;
        }
        file.commit()
    }
}

impl Write for AtomicFile {
    fn write(&mut self, bytes: &[u8]) -> io::Result<usize> {
        self.file.write(bytes)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.file.flush()
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if !self.temporary.as_os_str().is_empty() {
            let _ = std::fs::remove_file(&self.temporary);
        }
    }
}

/// Makes a rename durable; a file system that cannot sync a folder loses nothing else.
fn sync_folder(folder: &Path) {
    if let Ok(dir) = File::open(folder) {
        let _ = dir.sync_all();
    }
}

/// One input's identity: device and inode, through links.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
struct FileId {
    device: u64,
    inode: u64,
}

fn file_id(path: &Path) -> Option<FileId> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt as _;
        let metadata = std::fs::metadata(path).ok()?;
        Some(FileId {
            device: metadata.dev(),
            inode: metadata.ino(),
        })
    }
    #[cfg(not(unix))]
    {
        let _ = path;
        None
    }
}

/// The files a command reads, so that no output overwrites one of them.
#[derive(Debug, Default)]
pub struct Inputs {
    files: Vec<(PathBuf, Option<FileId>, Option<PathBuf>)>,
}

impl Inputs {
    /// No inputs yet.
    pub fn new() -> Inputs {
        Inputs::default()
    }

    /// Records an input (a path that does not exist is kept by name only).
    pub fn add(&mut self, path: &Path) {
        self.files.push((
            path.to_path_buf(),
            file_id(path),
            std::fs::canonicalize(path).ok(),
        ));
    }

    /// [`add`](Self::add) for each path.
    pub fn with(mut self, paths: impl IntoIterator<Item = impl AsRef<Path>>) -> Inputs {
        for path in paths {
            self.add(path.as_ref());
        }
        self
    }

    /// Refuses `output` if it is one of the inputs: the same device and inode through
    /// any links, or (where there are no inode numbers) the same canonical path.
    pub fn check_file(&self, output: &Path) -> Result<()> {
        let id = file_id(output);
        let canonical = std::fs::canonicalize(output).ok();
        for (input, input_id, input_canonical) in &self.files {
            let same = match (id, input_id) {
                (Some(a), Some(b)) => a == *b,
                _ => canonical.is_some() && canonical == *input_canonical,
            };
            if same {
                return Err(Error::SameAsInput {
                    output: output.to_path_buf(),
                    input: input.clone(),
                });
            }
        }
        Ok(())
    }

    /// Refuses replacing `folder` if an input lies inside it (or is it).
    pub fn check_folder(&self, folder: &Path) -> Result<()> {
        // The folder entry itself, not a link's target: a link is replaced, not entered.
        let Ok(metadata) = std::fs::symlink_metadata(folder) else {
            return Ok(());
        };
        if !metadata.is_dir() {
            return Ok(());
        }
        let Ok(folder_canonical) = std::fs::canonicalize(folder) else {
            return Ok(());
        };
        for (input, _, canonical) in &self.files {
            if canonical
                .as_ref()
                .is_some_and(|c| c.starts_with(&folder_canonical))
            {
                return Err(Error::InputInsideOutput {
                    folder: folder.to_path_buf(),
                    input: input.clone(),
                });
            }
        }
        Ok(())
    }
}

/// The longest folder name handed out, in bytes (a file name may have 255; the staging
/// name adds to it).
const MAX_NAME_BYTES: usize = 160;

/// A name safe as one folder or file name: control characters, `/` and `\` become `_`,
/// a leading `.` becomes `_` (so neither `..` nor a hidden name comes out), an empty
/// name becomes `session`, and a long one is cut at a character boundary.
pub fn sanitise_name(name: &str) -> String {
    let mut out = String::with_capacity(name.len());
    for c in name.chars() {
        let unsafe_char = c.is_control() || c == '/' || c == '\\' || (out.is_empty() && c == '.');
        let c = if unsafe_char { '_' } else { c };
        if out.len() + c.len_utf8() > MAX_NAME_BYTES {
            break;
        }
        out.push(c);
    }
    if out.is_empty() {
        out.push_str("session");
    }
    out
}

/// Is `name` one plain component (not `.`, `..`, empty, or with a separator)?
fn is_plain_name(name: &str) -> bool {
    let mut components = Path::new(name).components();
    matches!(
        (components.next(), components.next()),
        (Some(Component::Normal(n)), None) if n == name
    ) && !name.contains('\\')
}

/// A session folder name handed out by [`OutputFolder::claim`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Claim {
    /// The folder's name inside the output folder.
    pub folder: String,
    /// The name differs from the session's own (sanitised or suffixed).
    pub changed: bool,
}

/// The `--out` folder of a command that writes one folder per session (see the module
/// docs).
#[derive(Debug)]
pub struct OutputFolder {
    root: PathBuf,
    claimed: BTreeSet<String>,
}

impl OutputFolder {
    /// The folder `root` (created when the first session is staged).
    pub fn new(root: &Path) -> OutputFolder {
        OutputFolder {
            root: root.to_path_buf(),
            claimed: BTreeSet::new(),
        }
    }

    /// The output folder's path.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// A folder name for a session called `name`: [`sanitise_name`], with `-2`, `-3`,
    /// ... on a collision with a name claimed before in this run.
    pub fn claim(&mut self, name: &str) -> Claim {
        let base = sanitise_name(name);
        let mut folder = base.clone();
        let mut n = 1u32;
        while self.claimed.contains(&folder) {
            n = n.saturating_add(1);
            folder = format!("{base}-{n}");
        }
        self.claimed.insert(folder.clone());
        Claim {
            changed: folder != name,
            folder,
        }
    }

    /// The path of the folder `folder` (a name from [`claim`](Self::claim)) inside the
    /// output folder, checked to be one plain name.
    pub fn path_of(&self, folder: &str) -> Result<PathBuf> {
        inside(&self.root, folder)
    }

    /// A hidden temporary folder inside the output folder for the session folder
    /// `folder`, swapped into place by [`StagedFolder::commit`].
    pub fn stage(&self, folder: &str) -> Result<StagedFolder> {
        let destination = self.path_of(folder)?;
        // A folder (of an earlier run) or a symlink is replaced; a file is not ours.
        if let Ok(metadata) = std::fs::symlink_metadata(&destination) {
            if !metadata.is_dir() && !metadata.is_symlink() {
                return Err(Error::NotAFolder { path: destination });
            }
        }
        std::fs::create_dir_all(&self.root).map_err(Error::io("creating", &self.root))?;
        let temporary = self.root.join(format!(".{folder}.tmp-{}", unique()));
        create_folder(&temporary).map_err(Error::io("creating", &temporary))?;
        Ok(StagedFolder {
            destination,
            temporary,
        })
    }
}

fn create_folder(path: &Path) -> io::Result<()> {
    let mut builder = std::fs::DirBuilder::new();
    #[cfg(unix)]
    {
        use std::os::unix::fs::DirBuilderExt as _;
        builder.mode(0o755);
    }
    builder.create(path)
}

fn inside(folder: &Path, name: &str) -> Result<PathBuf> {
    if is_plain_name(name) {
        Ok(folder.join(name))
    } else {
        Err(Error::NotInside {
            name: name.to_owned(),
            folder: folder.to_path_buf(),
        })
    }
}

/// A session folder being written: files go into a hidden temporary folder that
/// [`commit`](Self::commit) swaps into place as one; dropped without a commit, it is
/// removed.
#[derive(Debug)]
pub struct StagedFolder {
    destination: PathBuf,
    temporary: PathBuf,
}

impl StagedFolder {
    /// The temporary folder the files are written into.
    pub fn path(&self) -> &Path {
        &self.temporary
    }

    /// Where the folder goes on commit.
    pub fn destination(&self) -> &Path {
        &self.destination
    }

    /// The temporary path of the file `name` (one plain name) in the folder.
    pub fn file(&self, name: &str) -> Result<PathBuf> {
        inside(&self.temporary, name)
    }

    /// The path the file `name` will have once committed.
    pub fn final_file(&self, name: &str) -> Result<PathBuf> {
        inside(&self.destination, name)
    }

    /// Puts the folder in place of the destination as one step: renamed there when
    /// nothing is there, else exchanged with what is there (a folder of an earlier run,
    /// or a symlink, which is replaced, never followed), and the old one removed. Two
    /// runs committing the same folder leave one run's folder whole.
    pub fn commit(self) -> Result<PathBuf> {
        self.commit_keeping(|_| true)
    }

    /// [`commit`](Self::commit), keeping what the user put in the old folder: every
    /// entry of the old folder that the new one lacks and that `is_ours` does not claim
    /// (a stale plot of an earlier run is ours; `notes.txt` is not) is moved into the
    /// new folder before the old one is removed. A symlink in the destination's place
    /// has no entries to keep.
    pub fn commit_keeping(mut self, is_ours: impl Fn(&str) -> bool) -> Result<PathBuf> {
        swap_into_place(&self.temporary, &self.destination)
            .map_err(Error::io("renaming into", &self.destination))?;
        // After the swap the temporary path holds the old folder (or nothing).
        let old = std::mem::take(&mut self.temporary);
        let kept = keep_foreign(&old, &self.destination, &is_ours);
        sync_folder(parent_of(&self.destination));
        if let Err(error) = kept {
            // What could not be moved stays in the old folder, which is kept (hidden,
            // beside the new one) and named, never deleted with the user's files.
            return Err(Error::io("moving your files from", &old)(error));
        }
        remove_entry(&old);
        Ok(self.destination.clone())
    }
}

impl Drop for StagedFolder {
    fn drop(&mut self) {
        if !self.temporary.as_os_str().is_empty() {
            remove_entry(&self.temporary);
        }
    }
}

/// Moves the entries of the folder `old` (not followed if a link) that `new` lacks and
/// `is_ours` does not claim into `new`. The first failure is returned after the others
/// were tried; an entry that could not be moved is left in `old`.
fn keep_foreign(old: &Path, new: &Path, is_ours: &dyn Fn(&str) -> bool) -> io::Result<()> {
    match std::fs::symlink_metadata(old) {
        Ok(m) if m.is_dir() => {}
        _ => return Ok(()),
    }
    let mut first_error = None;
    for entry in std::fs::read_dir(old)? {
        let entry = entry?;
        let name = entry.file_name();
        let keep = name.to_str().is_none_or(|name| !is_ours(name));
        let target = new.join(&name);
        if !keep || std::fs::symlink_metadata(&target).is_ok() {
            continue;
        }
        if let Err(error) = std::fs::rename(entry.path(), &target) {
            first_error.get_or_insert(error);
        }
    }
    first_error.map_or(Ok(()), Err)
}

/// Removes a folder tree or a single entry (a symlink itself, not its target).
fn remove_entry(path: &Path) {
    match std::fs::symlink_metadata(path) {
        Ok(m) if m.is_dir() => {
            let _ = std::fs::remove_dir_all(path);
        }
        Ok(_) => {
            let _ = std::fs::remove_file(path);
        }
        Err(_) => {}
    }
}

#[cfg(target_os = "linux")]
fn rename2(from: &Path, to: &Path, flags: libc::c_uint) -> io::Result<()> {
    use std::ffi::CString;
    use std::os::unix::ffi::OsStrExt as _;
    let c = |p: &Path| {
        CString::new(p.as_os_str().as_bytes()).map_err(|_| io::Error::other("a NUL in the path"))
    };
    let (from, to) = (c(from)?, c(to)?);
    // SAFETY: both paths are NUL-terminated strings that outlive the call.
    let status = unsafe {
        libc::syscall(
            libc::SYS_renameat2,
            libc::AT_FDCWD,
            from.as_ptr(),
            libc::AT_FDCWD,
            to.as_ptr(),
            flags,
        )
    };
    if status == 0 {
        Ok(())
    } else {
        Err(io::Error::last_os_error())
    }
}

/// Moves `staged` to `destination`; whatever was at `destination` ends at `staged`.
#[cfg(target_os = "linux")]
fn swap_into_place(staged: &Path, destination: &Path) -> io::Result<()> {
    // A file system or kernel without renameat2's flags: the two-rename fallback.
    let unsupported = |e: &io::Error| matches!(e.raw_os_error(), Some(libc::EINVAL | libc::ENOSYS));
    loop {
        match rename2(staged, destination, libc::RENAME_NOREPLACE) {
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {}
            Err(e) if unsupported(&e) => return swap_by_renames(staged, destination),
            other => return other,
        }
        match rename2(staged, destination, libc::RENAME_EXCHANGE) {
            // Removed between the two calls: place it again.
            Err(e) if e.kind() == io::ErrorKind::NotFound => continue,
            Err(e) if unsupported(&e) => return swap_by_renames(staged, destination),
            other => return other,
        }
    }
}

/// [`swap_by_renames`] where there is no exchange.
#[cfg(not(target_os = "linux"))]
fn swap_into_place(staged: &Path, destination: &Path) -> io::Result<()> {
    swap_by_renames(staged, destination)
}

/// Moves `staged` to `destination` in two renames: the old entry is moved aside first,
/// so a reader sees either folder whole, or for a moment none.
fn swap_by_renames(staged: &Path, destination: &Path) -> io::Result<()> {
    if std::fs::symlink_metadata(destination).is_ok() {
        let aside = parent_of(destination).join(format!(".old.tmp-{}", unique()));
        std::fs::rename(destination, &aside)?;
        std::fs::rename(staged, destination)?;
        return std::fs::rename(&aside, staged);
    }
    std::fs::rename(staged, destination)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("shocklog-files-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn an_io_error_says_the_os_error_once_in_a_chain() {
        let error = AtomicFile::create(Path::new("/nonexistent-shocklog-dir/x.csv")).unwrap_err();
        let mut chain = error.to_string();
        let mut cause = std::error::Error::source(&error);
        while let Some(c) = cause {
            chain.push_str(&format!(": {c}"));
            cause = c.source();
        }
        assert_eq!(chain.matches("os error 2").count(), 1, "{chain}");
        assert!(chain.contains("/nonexistent-shocklog-dir"), "{chain}");
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    #[test]
    fn an_atomic_file_replaces_only_when_committed() {
        let dir = scratch("atomic");
        let path = dir.join("out.csv");
        std::fs::write(&path, "old").unwrap();
        let mut file = AtomicFile::create(&path).unwrap();
        file.write_all(b"new, half").unwrap();
        drop(file);
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "old");
        assert_eq!(names(&dir), ["out.csv"], "no temporary file left");
        let failed = AtomicFile::write_with(&path, |w: &mut dyn Write| {
            w.write_all(b"partial")?;
            Err(io::Error::other("disk full"))
        });
        assert!(failed.unwrap_err().to_string().contains("out.csv"));
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "old");
        AtomicFile::write_with(&path, |w| w.write_all(b"new")).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "new");
        assert_eq!(names(&dir), ["out.csv"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn a_symlink_is_replaced_never_written_through() {
        let dir = scratch("link");
        let target = dir.join("target.txt");
        std::fs::write(&target, "precious").unwrap();
        let link = dir.join("out.txt");
        std::os::unix::fs::symlink(&target, &link).unwrap();
        AtomicFile::write_with(&link, |w| w.write_all(b"output")).unwrap();
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "precious");
        assert!(!std::fs::symlink_metadata(&link).unwrap().is_symlink());
        assert_eq!(std::fs::read_to_string(&link).unwrap(), "output");
        std::os::unix::fs::symlink(&target, dir.join("new.mcap")).unwrap();
        let error = create_new_file(&dir.join("new.mcap")).unwrap_err();
        assert!(error.is_usage(), "{error}");
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "precious");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn an_input_is_recognised_through_links() {
        let dir = scratch("inputs");
        let log = dir.join("a.log");
        std::fs::write(&log, "x").unwrap();
        let link = dir.join("L.log");
        std::os::unix::fs::symlink(&log, &link).unwrap();
        let hard = dir.join("hard.log");
        std::fs::hard_link(&log, &hard).unwrap();
        let inputs = Inputs::new().with([&log]);
        for output in [&log, &link, &hard] {
            let error = inputs.check_file(output).unwrap_err();
            assert!(error.is_usage());
            assert!(error.to_string().contains("a.log"), "{error}");
        }
        inputs.check_file(&dir.join("other.log")).unwrap();
        let error = inputs.check_folder(&dir).unwrap_err();
        assert!(error.to_string().contains("holds the input"), "{error}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn names_are_sanitised_and_suffixed() {
        assert_eq!(sanitise_name(".."), "_.");
        assert_eq!(sanitise_name("a/../b"), "a_.._b");
        assert_eq!(sanitise_name("x\u{1b}[2J\n"), "x_[2J_");
        assert_eq!(sanitise_name(""), "session");
        assert_eq!(sanitise_name("autocross"), "autocross");
        assert!(sanitise_name(&"é".repeat(200)).len() <= MAX_NAME_BYTES);
        let mut out = OutputFolder::new(Path::new("reports"));
        assert_eq!(out.claim("run").folder, "run");
        assert_eq!(
            out.claim("run"),
            Claim {
                folder: "run-2".into(),
                changed: true
            }
        );
        assert_eq!(out.claim("run").folder, "run-3");
        assert!(out.path_of("..").is_err());
        assert!(out.path_of("a/b").is_err());
        assert!(out.path_of("").is_err());
        assert_eq!(out.path_of("run").unwrap(), Path::new("reports/run"));
    }

    #[test]
    fn a_staged_folder_replaces_the_old_one_whole() {
        let dir = scratch("staged");
        let out = OutputFolder::new(&dir.join("out"));
        let first = out.stage("s").unwrap();
        std::fs::write(first.file("a.txt").unwrap(), "1").unwrap();
        std::fs::write(first.file("old-only.txt").unwrap(), "1").unwrap();
        assert!(first.file("../x").is_err());
        let placed = first.commit().unwrap();
        assert_eq!(names(&placed), ["a.txt", "old-only.txt"]);
        let second = out.stage("s").unwrap();
        std::fs::write(second.file("a.txt").unwrap(), "2").unwrap();
        let abandoned = out.stage("s").unwrap();
        std::fs::write(abandoned.file("a.txt").unwrap(), "3").unwrap();
        drop(abandoned);
        second.commit().unwrap();
        assert_eq!(names(&placed), ["a.txt"]);
        assert_eq!(std::fs::read_to_string(placed.join("a.txt")).unwrap(), "2");
        assert_eq!(names(&dir.join("out")), ["s"], "no staging folder left");
        std::fs::write(dir.join("out/file"), "mine").unwrap();
        assert!(out.stage("file").unwrap_err().is_usage());
        assert_eq!(
            std::fs::read_to_string(dir.join("out/file")).unwrap(),
            "mine"
        );
        let (staged, destination) = (dir.join("out/.x"), dir.join("out/x"));
        std::fs::create_dir(&staged).unwrap();
        std::fs::create_dir(&destination).unwrap();
        std::fs::write(staged.join("new"), "").unwrap();
        swap_by_renames(&staged, &destination).unwrap();
        assert_eq!(names(&destination), ["new"]);
        assert!(
            names(&staged).is_empty(),
            "the old folder moved to the staging name"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn a_symlinked_session_folder_is_replaced_not_entered() {
        let dir = scratch("staged-link");
        let elsewhere = dir.join("elsewhere");
        std::fs::create_dir_all(&elsewhere).unwrap();
        std::fs::write(elsewhere.join("index.html"), "keep").unwrap();
        std::fs::create_dir_all(dir.join("out")).unwrap();
        std::os::unix::fs::symlink(&elsewhere, dir.join("out/s")).unwrap();
        let out = OutputFolder::new(&dir.join("out"));
        let staged = out.stage("s").unwrap();
        std::fs::write(staged.file("index.html").unwrap(), "new").unwrap();
        staged.commit().unwrap();
        assert_eq!(
            std::fs::read_to_string(elsewhere.join("index.html")).unwrap(),
            "keep"
        );
        assert!(std::fs::symlink_metadata(dir.join("out/s"))
            .unwrap()
            .is_dir());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
