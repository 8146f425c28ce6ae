//! Outputs that are symlinks, FIFOs and character devices, and signals: every command exits
//! with 128 + the signal on SIGINT, SIGTERM and SIGHUP, even while it reads its mesh, and
//! leaves no temporary behind.

use std::io::Read;
use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use crate::util::{BIN, ok, s, scene, write};

/// Makes a FIFO at `path` with mkfifo(1).
fn mkfifo(path: &Path) {
    let st = Command::new("mkfifo").arg(path).status().expect("mkfifo");
    assert!(st.success());
}

/// Sends `signal` (a name such as TERM) to `child` with kill(1).
fn signal(child: &Child, signal: &str) {
    let st = Command::new("kill")
        .arg(format!("-{signal}"))
        .arg(child.id().to_string())
        .status()
        .expect("kill");
    assert!(st.success());
}

/// Waits for `child` (killing it after a minute, so that a process ignoring the signal fails
/// the test rather than hanging it) and returns its exit code and stderr.
fn finish(mut child: Child) -> (Option<i32>, String) {
    let start = Instant::now();
    while child.try_wait().expect("wait").is_none() {
        if start.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = child.wait_with_output().expect("output");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Whether `dir` holds one of the outputs' temporaries.
fn has_temporary(dir: &Path) -> bool {
    std::fs::read_dir(dir).expect("ls").any(|e| {
        e.expect("entry")
            .file_name()
            .to_string_lossy()
            .starts_with(".obscurance-")
    })
}

#[test]
fn a_symlink_output_replaces_its_target_and_stays_a_link() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let points = write(d, "p.csv", "0.5,0.5,0.5,0,1,0\n");
    let target = write(d, "target.csv", "old");
    let link = d.join("link.csv");
    std::os::unix::fs::symlink("target.csv", &link).expect("symlink");
    let box_obj = scene("box.obj");
    ok(&[
        "points",
        &box_obj,
        "--input",
        s(&points),
        "--out",
        s(&link),
        "-q",
    ]);
    assert!(
        std::fs::symlink_metadata(&link)
            .expect("lstat")
            .file_type()
            .is_symlink()
    );
    let text = std::fs::read_to_string(&target).expect("target");
    assert!(text.starts_with("x,y,z,nx,ny,nz,obscurance\n"), "{text}");
    // A symlink to nothing is refused.
    let dangling = d.join("dangling.csv");
    std::os::unix::fs::symlink("nothing.csv", &dangling).expect("symlink");
    let o = crate::util::run(&[
        "points",
        &box_obj,
        "--input",
        s(&points),
        "--out",
        s(&dangling),
    ]);
    assert!(!o.status.success());
    assert!(!d.join("nothing.csv").exists());
}

#[test]
fn a_fifo_output_is_written_into_and_stays_a_fifo() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let points = write(d, "p.csv", "0.5,0.5,0.5,0,1,0\n");
    let fifo = d.join("out.csv");
    mkfifo(&fifo);
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(fifo).expect("read fifo"))
    };
    ok(&[
        "points",
        &scene("box.obj"),
        "--input",
        s(&points),
        "--out",
        s(&fifo),
        "-q",
    ]);
    // Checked before waiting for the reader, which a replaced FIFO leaves waiting forever.
    let kind = std::fs::metadata(&fifo).expect("stat").file_type();
    assert!(kind.is_fifo());
    let text = reader.join().expect("reader");
    assert!(text.starts_with("x,y,z,nx,ny,nz,obscurance\n"), "{text}");
    assert!(!has_temporary(d));
}

#[test]
fn a_character_device_output_is_written_into_not_replaced() {
    let dir = tempfile::tempdir().expect("tempdir");
    let null = dir.path().join("null");
    // A private null device (root only; elsewhere, and where devices cannot be made, /dev/null
    // itself is safe to use, as only a bad build would replace it).
    let made = Command::new("mknod")
        .args([s(&null), "c", "1", "3"])
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|st| st.success());
    let null = if made { null } else { "/dev/null".into() };
    let points = write(dir.path(), "p.csv", "0.5,0.5,0.5,0,1,0\n");
    ok(&[
        "points",
        &scene("box.obj"),
        "--input",
        s(&points),
        "--out",
        s(&null),
        "-q",
    ]);
    assert!(
        std::fs::metadata(&null)
            .expect("stat")
            .file_type()
            .is_char_device()
    );
}

/// Starts `args` with a large OBJ as its mesh (a FIFO is refused: inputs are regular files),
/// sends `sig` once the command has the mesh open (it is then loading it) and returns the exit
/// code.
fn signalled_while_loading(args: &[&str], sig: &str) -> (Option<i32>, String) {
    let dir = tempfile::tempdir().expect("tempdir");
    let mesh = dir.path().join("mesh.obj");
    let mut text = "v 0.125 0.25 0.5\n".repeat(1 << 21);
    text.push_str("f 1 2 3\n");
    std::fs::write(&mesh, text).expect("write mesh");
    let out = dir.path().join("out");
    let args: Vec<String> = args
        .iter()
        .map(|a| a.replace("MESH", s(&mesh)).replace("OUT", s(&out)))
        .collect();
    let child = Command::new(BIN)
        .args(&args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    // The command is loading once one of its descriptors is the mesh.
    let fds = PathBuf::from(format!("/proc/{}/fd", child.id()));
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(10) {
        let open = std::fs::read_dir(&fds)
            .into_iter()
            .flatten()
            .flatten()
            .any(|e| std::fs::read_link(e.path()).is_ok_and(|l| l == mesh));
        if open {
            break;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    signal(&child, sig);
    let r = finish(child);
    assert!(!has_temporary(dir.path()));
    r
}

#[test]
fn every_command_exits_on_a_signal_while_it_reads_its_mesh() {
    let dir = tempfile::tempdir().expect("tempdir");
    let points = write(dir.path(), "p.csv", "0.5,0.5,0.5,0,1,0\n");
    let bake: &[&str] = &["bake", "MESH", "--per-vertex", "OUT.ply"];
    let render: &[&str] = &["render", "MESH", "--out", "OUT.exr"];
    let points: &[&str] = &["points", "MESH", "--input", s(&points), "--out", "OUT.csv"];
    for (args, sig, code) in [
        (bake, "TERM", 143),
        (bake, "INT", 130),
        (bake, "HUP", 129),
        (render, "TERM", 143),
        (points, "INT", 130),
    ] {
        let (got, err) = signalled_while_loading(args, sig);
        assert_eq!(got, Some(code), "{args:?} SIG{sig}: {err}");
        assert!(err.contains(&format!("interrupted by SIG{sig}")), "{err}");
    }
}

#[test]
fn a_signal_during_the_final_write_leaves_no_temporary_and_the_old_outputs() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    // The PLY goes to a FIFO, which gets its bytes before the CSV's temporary is renamed;
    // reading a little and then no more holds the command inside its final write.
    let fifo = d.join("out.ply");
    mkfifo(&fifo);
    let csv = write(d, "out.csv", "old");
    let args = [
        "bake",
        &scene("box.obj"),
        "--per-vertex",
        s(&fifo),
        "--csv",
        s(&csv),
    ];
    let child = Command::new(BIN)
        .args(args)
        .args(["--samples", "2", "-q"])
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    let (tx, rx) = std::sync::mpsc::channel();
    let (done, exited) = std::sync::mpsc::channel::<()>();
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || {
            let mut f = std::fs::File::open(fifo).expect("open fifo");
            let mut first = [0u8; 16];
            f.read_exact(&mut first).expect("read");
            tx.send(()).expect("send");
            // Keep the FIFO open, unread, until the command has exited.
            let _ = exited.recv();
            drop(f);
        })
    };
    rx.recv_timeout(Duration::from_secs(60))
        .expect("the bake writes its PLY");
    assert!(
        has_temporary(d),
        "the CSV's temporary exists while the PLY is written"
    );
    signal(&child, "TERM");
    let (code, err) = finish(child);
    done.send(()).expect("send");
    assert_eq!(code, Some(143), "{err}");
    assert!(!has_temporary(d));
    assert_eq!(std::fs::read(&csv).expect("csv"), b"old");
    reader.join().expect("reader");
}

/// The temporaries in `dir`.
fn temporaries(dir: &Path) -> Vec<std::path::PathBuf> {
    std::fs::read_dir(dir)
        .expect("ls")
        .map(|e| e.expect("entry").path())
        .filter(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with(".obscurance-"))
        })
        .collect()
}

/// Sets the modification time of `path` an hour back, past any sweep's margin.
fn age(path: &Path) {
    let hour_ago = std::time::SystemTime::now() - Duration::from_secs(3600);
    std::fs::File::options()
        .write(true)
        .open(path)
        .and_then(|f| f.set_modified(hour_ago))
        .expect("age");
}

/// A writer killed by SIGKILL leaves its temporary; the next command that commits into that
/// folder removes it. While the writer lives (held here opening its FIFO output, with its
/// CSV's temporary written), a commit beside it leaves the temporary alone, however old.
#[test]
fn a_killed_writers_temporary_is_removed_by_the_next_commit_into_its_folder() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let fifo = d.join("out.ply");
    mkfifo(&fifo);
    let csv = d.join("out.csv");
    let mut child = Command::new(BIN)
        .args([
            "bake",
            &scene("box.obj"),
            "--per-vertex",
            s(&fifo),
            "--csv",
            s(&csv),
        ])
        .args(["--samples", "2", "-q"])
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn");
    // No reader ever opens the FIFO: once the CSV's temporary is there, the bake waits in its
    // commit for one, alive and holding the temporary.
    let start = Instant::now();
    let temp = loop {
        if let [t] = &temporaries(d)[..] {
            break t.clone();
        }
        assert!(start.elapsed() < Duration::from_secs(60), "no temporary");
        assert!(child.try_wait().expect("wait").is_none(), "the bake ended");
        std::thread::sleep(Duration::from_millis(20));
    };
    age(&temp);
    let points = write(d, "p.csv", "0.5,0.5,0.5,0,1,0\n");
    let commit_beside = || {
        let args = ["points", &scene("box.obj"), "--input", s(&points), "--out"];
        ok(&[&args[..], &[s(&d.join("o.csv")), "-q"]].concat());
    };
    commit_beside();
    assert!(temp.exists(), "a live writer's temporary was removed");
    child.kill().expect("SIGKILL");
    child.wait().expect("wait");
    assert_eq!(
        temporaries(d),
        std::slice::from_ref(&temp),
        "SIGKILL leaves the temporary"
    );
    commit_beside();
    assert!(temporaries(d).is_empty(), "{:?}", temporaries(d));
    assert!(!csv.exists());
}
