//! The release `castl` binary's link layout (docs/performance.md, "The binary's resident
//! size"; issue 17, item 4).
//!
//! A run of castl executes about 1.5 MiB of its 8.5 MiB of machine code, scattered over the
//! whole text segment; the kernel maps file pages around every page a run touches (fault-around,
//! whole large folios), so a run on a small task kept 6 MiB of the binary resident. Two link
//! arguments, for the `castl` binary of a release build only:
//!
//! - `--symbol-ordering-file=link/castl.order`: the functions that profiled runs touch, linked
//!   first and together (`link/profile.sh` writes the file). A name the build does not define is
//!   skipped, so a stale file costs only the saving, never the build.
//! - `-z pack-relative-relocs` (RELR): the position-independent binary's relative relocations
//!   packed into a bitmap instead of 24 bytes each (390 KiB, all read at every start).
//!
//! Both are tried first on an empty program linked the way this build links, and run where the
//! build is for this machine; arguments the linker or the C library does not take are left out,
//! so a build with another linker (GNU ld) or an older glibc (before 2.36) is a build without
//! them. `CASTL_LINK_LAYOUT=off` leaves both out.
//!
//! Rust's symbol names carry a hash of the toolchain and the dependency graph, so the file's
//! header records the `rustc -V` and the `Cargo.lock` (its POSIX `cksum`) it was written with,
//! and a release build with others says, as a warning, that the file should be written again.

use std::env;
use std::ffi::OsString;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=link/castl.order");
    println!("cargo:rerun-if-changed=Cargo.lock");
    println!("cargo:rerun-if-env-changed=CASTL_LINK_LAYOUT");
    cxx_runtime();
    if env::var("PROFILE").as_deref() != Ok("release")
        || env::var("CASTL_LINK_LAYOUT").as_deref() == Ok("off")
        || env::var("CARGO_CFG_TARGET_OS").as_deref() != Ok("linux")
    {
        return;
    }
    let (Some(manifest), Some(out)) = (env::var_os("CARGO_MANIFEST_DIR"), env::var_os("OUT_DIR"))
    else {
        return;
    };
    let order = Path::new(&manifest).join("link").join("castl.order");
    let out = PathBuf::from(out);
    let ordering = [
        format!("-Wl,--symbol-ordering-file={}", order.display()),
        "-Wl,--no-warn-symbol-ordering".to_string(),
    ];
    let relr = ["-Wl,-z,pack-relative-relocs".to_string()];
    let mut chosen: Vec<String> = Vec::new();
    for group in [&ordering[..], &relr[..]] {
        let mut trial = chosen.clone();
        trial.extend(group.iter().cloned());
        if (group == &ordering[..] && !order.is_file()) || !links(&out, &trial) {
            continue;
        }
        chosen = trial;
    }
    if chosen.iter().any(|a| a.contains("symbol-ordering-file"))
        && let Some(why) = stale(&order, Path::new(&manifest))
    {
        println!(
            "cargo:warning=link/castl.order was written {why}: its Rust names may not be \
             this build's, so the binary is correct but may keep more of itself in memory; \
             run link/profile.sh to write the file again"
        );
    }
    for arg in chosen {
        println!("cargo:rustc-link-arg-bin=castl={arg}");
    }
}

/// The C++ runtime CaDiCaL needs, when this build names it (docs/performance.md, "The C++
/// runtime linked in").
///
/// The repository's `.cargo/config.toml` sets `CXXSTDLIB_<target>` empty for Linux targets,
/// which tells the `cc` crate in the `cadical` crate's build to name no C++ library; castl
/// names it here instead. A release build links `libstdc++.a` at the end of each link: in
/// the `castl` binary after mimalloc's object, which already defines `operator new` and
/// `delete` (so libstdc++'s are not taken). Starting castl then no longer loads and
/// relocates the shared libstdc++, a large part of a short run's time (validating a 46-step
/// plan). Debug builds, `--features z3` (whose libz3 brings the shared libstdc++ anyway) and
/// toolchains without `libstdc++.a` (Fedora's without its static package) link the shared
/// one. A Clang, which the `cadical` build gives libc++, names that library itself; a build
/// without the variable (castl as another crate's dependency) keeps the `cc` crate's
/// default, and so does one where it is set to a library (`CXXSTDLIB_<target>=c++` in the
/// environment wins over the file). `CASTL_STATIC_CXX=off` links the shared libstdc++.
fn cxx_runtime() {
    println!("cargo:rerun-if-env-changed=CASTL_STATIC_CXX");
    let Ok(target) = env::var("TARGET") else {
        return;
    };
    let key = format!("CXXSTDLIB_{}", target.replace('-', "_"));
    println!("cargo:rerun-if-env-changed={key}");
    if env::var_os(&key).is_none_or(|v| !v.is_empty()) {
        return;
    }
    let compiler = cc::Build::new()
        .cpp(true)
        .cargo_metadata(false)
        .get_compiler();
    if compiler.is_like_clang() {
        return;
    }
    let shared = "-lstdc++".to_string();
    let archive = Command::new(compiler.path())
        .arg("-print-file-name=libstdc++.a")
        .output()
        .ok()
        .map(|o| PathBuf::from(String::from_utf8_lossy(&o.stdout).trim()));
    let statically = [
        "-Wl,-Bstatic".to_string(),
        "-lstdc++".to_string(),
        "-Wl,-Bdynamic".to_string(),
    ];
    let chosen = if env::var("PROFILE").as_deref() == Ok("release")
        && env::var_os("CARGO_FEATURE_Z3").is_none()
        && env::var("CASTL_STATIC_CXX").as_deref() != Ok("off")
        && archive.is_some_and(|a| a.is_absolute() && a.is_file())
        && env::var_os("OUT_DIR").is_some_and(|out| links(Path::new(&out), &statically))
    {
        statically.to_vec()
    } else {
        vec![shared]
    };
    // Every binary this package links, tests too (the library's own test binary and the
    // doctests link CaDiCaL without the `castl` binary's mimalloc: there libstdc++'s
    // `operator new` is the one taken).
    for arg in chosen {
        println!("cargo:rustc-link-arg={arg}");
    }
}

/// Why `order`'s names may not be this build's: another toolchain or another `Cargo.lock`
/// than its header records; `None` when both are the same.
fn stale(order: &Path, manifest: &Path) -> Option<String> {
    let text = fs::read_to_string(order).ok()?;
    let header = |key: &str| {
        text.lines()
            .take_while(|l| l.starts_with('#'))
            .find_map(|l| l.strip_prefix(key).map(str::trim))
    };
    let rustc = env::var_os("RUSTC")
        .and_then(|r| Command::new(r).arg("-V").output().ok())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_default();
    let lock = fs::read(manifest.join("Cargo.lock"))
        .map(|b| cksum(&b).to_string())
        .unwrap_or_default();
    match (header("# rustc:"), header("# Cargo.lock:")) {
        (Some(r), _) if r != rustc => Some(format!("with {r}, and this build is {rustc}")),
        (_, Some(l)) if l != lock => Some(format!(
            "for another Cargo.lock (cksum {l}; this one's is {lock})"
        )),
        (Some(_), Some(_)) => None,
        _ => Some("without a header".to_string()),
    }
}

/// POSIX `cksum`: CRC-32 (polynomial 0x04C11DB7, most significant bit first) over the bytes
/// and then the length's bytes, least significant first, complemented.
fn cksum(bytes: &[u8]) -> u32 {
    fn step(crc: u32, byte: u8) -> u32 {
        let mut c = crc ^ (u32::from(byte) << 24);
        for _ in 0..8 {
            c = if c & 0x8000_0000 != 0 {
                (c << 1) ^ 0x04C1_1DB7
            } else {
                c << 1
            };
        }
        c
    }
    let mut crc = bytes.iter().fold(0, |c, &b| step(c, b));
    let mut len = bytes.len();
    while len > 0 {
        crc = step(crc, (len & 0xff) as u8);
        len >>= 8;
    }
    !crc
}

/// Whether an empty program links with `args` as this build links (its rustc, target,
/// `RUSTFLAGS` and configured linker), and, when it is built for this machine, runs.
fn links(out: &Path, args: &[String]) -> bool {
    let (Some(rustc), Some(target)) = (env::var_os("RUSTC"), env::var_os("TARGET")) else {
        return false;
    };
    let source = out.join("link-probe.rs");
    let program = out.join("link-probe");
    if fs::write(&source, "fn main() {}\n").is_err() {
        return false;
    }
    let _ = fs::remove_file(&program);
    let mut cmd = Command::new(rustc);
    cmd.arg("--crate-type=bin")
        .arg("--crate-name=castl_link_probe")
        .arg("--edition=2021")
        .arg("-Copt-level=0")
        .arg("--target")
        .arg(&target)
        .arg("-o")
        .arg(&program)
        .arg(&source);
    if let Ok(flags) = env::var("CARGO_ENCODED_RUSTFLAGS") {
        cmd.args(flags.split('\u{1f}').filter(|f| !f.is_empty()));
    }
    if let Some(linker) = env::var_os("RUSTC_LINKER") {
        let mut arg = OsString::from("-Clinker=");
        arg.push(linker);
        cmd.arg(arg);
    }
    for a in args {
        cmd.arg(format!("-Clink-arg={a}"));
    }
    let built = cmd
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !built {
        return false;
    }
    if env::var_os("HOST") != Some(target) {
        // Cross-compiled: it cannot be run here, so nothing says its C library reads RELR.
        return !args.iter().any(|a| a.contains("pack-relative-relocs"));
    }
    Command::new(&program)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}
