//! The checked-in header `include/ismc_nn.h` is what cbindgen makes of this crate now (with the
//! two edits of [`iso_c90`]), and it compiles cleanly as C89, C99 and C11 and as C++98 and C++17
//! with `-Wall -Wextra -Werror -pedantic -Wconversion -Wshadow -Wcast-align -Wsign-conversion`
//! (and, in C, `-Wstrict-prototypes -Wmissing-prototypes`), by gcc and by clang.
//!
//! The compilers are gcc, g++, clang and clang++: without one, its test says it is skipped and why, unless
//! `USM_REQUIRE_QEMU=1` (the switch CI sets for every test that needs an outside tool): then it
//! fails.

use std::path::{Path, PathBuf};
use std::process::Command;

fn crate_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn header_path() -> PathBuf {
    crate_dir().join("include").join("ismc_nn.h")
}

/// cbindgen's C in ISO C90 (and C++98): its `// __cplusplus` comments after `#endif` and
/// `extern "C"` as `/* */` comments, and no comma after an enum's last enumerator (a C99 and
/// C++11 addition). Panics if cbindgen wrote neither form, so that a change of its output is
/// seen here rather than in a C89 project.
fn iso_c90(header: &str) -> String {
    assert!(
        header.contains("// __cplusplus"),
        "cbindgen no longer writes `// __cplusplus`: see iso_c90 in tests/header.rs"
    );
    let lines: Vec<String> = header
        .lines()
        .map(|l| match l.split_once("// ") {
            Some((code, comment)) if code.trim_start().starts_with('#') || code.trim() == "}" => {
                format!("{code}/* {comment} */")
            }
            _ => l.to_string(),
        })
        .collect();
    // (a C enum's last enumerator would lose its comma here; the header has none: the statuses
    // are int32_t constants)
    let mut out = String::with_capacity(header.len());
    for (i, line) in lines.iter().enumerate() {
        let closes = lines.get(i + 1).is_some_and(|next| next.starts_with('}'));
        match line.strip_suffix(',') {
            Some(last) if closes && line.starts_with("  ") => out.push_str(last),
            _ => out.push_str(line),
        }
        out.push('\n');
    }
    out
}

/// The header as cbindgen generates it from `src/` with `cbindgen.toml`, in ISO C90.
fn generated() -> String {
    let dir = crate_dir();
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml"))
        .unwrap_or_else(|e| panic!("cbindgen.toml: {e}"));
    let bindings = cbindgen::Builder::new()
        .with_config(config)
        .with_src(dir.join("src").join("lib.rs"))
        .generate()
        .unwrap_or_else(|e| panic!("cbindgen cannot generate the header: {e}"));
    let mut bytes = Vec::new();
    bindings.write(&mut bytes);
    iso_c90(&String::from_utf8(bytes).expect("cbindgen writes UTF-8"))
}

#[test]
fn header_is_up_to_date() {
    let fresh = generated();
    let path = header_path();
    if std::env::var_os("ISMC_NN_C_UPDATE_HEADER").is_some_and(|v| v == "1") {
        std::fs::write(&path, &fresh).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        return;
    }
    let checked_in = std::fs::read_to_string(&path).unwrap_or_default();
    if checked_in != fresh {
        let first = checked_in
            .lines()
            .zip(fresh.lines())
            .position(|(a, b)| a != b)
            .unwrap_or(checked_in.lines().count().min(fresh.lines().count()));
        panic!(
            "{} is out of date (first difference at line {}); update it with\n    \
             ISMC_NN_C_UPDATE_HEADER=1 cargo test -p ismc-nn-c --test testsuite header_is_up_to_date\n\
             and check it in",
            path.display(),
            first + 1
        );
    }
}

#[test]
fn header_carries_the_docs_a_guard_and_extern_c() {
    let h = std::fs::read_to_string(header_path()).expect("the header is checked in");
    for needle in [
        "#ifndef ISMC_NN_H",
        "#define ISMC_NN_H",
        "extern \"C\" {",
        "#define ISMC_NN3_SIZE 328",
        "#define ISMC_NN3_ALIGN 4",
        "#define ISMC_NN5_SIZE 376",
        "IsmcNnStatus ismc_nn3_step(",
        "IsmcNnStatus ismc_nn5_init(",
        // a doc comment of a field, carried over from the Rust source
        "`k1` of eq. (8) (dimensionless), > 0. Paper: 10.",
        "#define ISMC_NN_STATUS_BAD_SETTINGS 4",
        // statuses of a fixed size, not a C enum
        "typedef int32_t IsmcNnStatus;",
        "#define ISMC_NN_ABI_VERSION 2",
        "uint32_t ismc_nn_abi_version(void);",
        "IsmcNnStatus ismc_nn3_save(",
        "IsmcNnStatus ismc_nn5_restore(",
        "#define ISMC_NN3_SAVED_SIZE 32",
        "#define ISMC_NN3_SETTINGS_SIZE 128",
        "_Static_assert(sizeof(IsmcNn3Settings) == ISMC_NN3_SETTINGS_SIZE",
    ] {
        assert!(h.contains(needle), "the header has no {needle:?}");
    }
}

/// Whether tools that are missing must fail the test rather than skip it.
fn required() -> bool {
    std::env::var_os("USM_REQUIRE_QEMU").is_some_and(|v| v == "1")
}

fn have(compiler: &str) -> bool {
    Command::new(compiler)
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

/// Compiles a translation unit that includes the header and uses every type, with `compiler`
/// in language `std`, every warning a firmware project commonly turns on made an error.
fn compile(compiler: &str, std: &str, ext: &str) {
    if !have(compiler) {
        let package = if compiler.starts_with("clang") {
            "clang"
        } else {
            compiler
        };
        let why = format!("{compiler} is not installed (Debian: {package})");
        assert!(!required(), "USM_REQUIRE_QEMU=1 but {why}");
        println!("skipped: {why}");
        return;
    }
    let dir = tempfile_dir();
    let src = dir.join(format!("use_header.{ext}"));
    std::fs::write(
        &src,
        r#"#include "ismc_nn.h"
int use_header(void);
int use_header(void) {
    IsmcNn3 c3;
    IsmcNn5 c5;
    IsmcNn3Settings s3;
    IsmcNn5Settings s5;
    IsmcNn3Output o3;
    IsmcNn5Output o5;
    IsmcNn3State t3;
    IsmcNn5State t5;
    char message[128];
    IsmcNnStatus status;
    int bad = 0;
    bad |= sizeof c3 != ISMC_NN3_SIZE;
    bad |= sizeof c5 != ISMC_NN5_SIZE;
    bad |= ismc_nn3_default_settings(&s3) != ISMC_NN_STATUS_OK;
    bad |= ismc_nn5_default_settings(&s5) != ISMC_NN_STATUS_OK;
    status = ismc_nn3_init(&c3, &s3, message, sizeof message);
    bad |= status != ISMC_NN_STATUS_OK;
    bad |= ismc_nn_status_text(status)[0] == '\0';
    bad |= ismc_nn5_init(&c5, &s5, NULL, 0) != ISMC_NN_STATUS_OK;
    bad |= ismc_nn3_step(&c3, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, &o3) != ISMC_NN_STATUS_OK;
    bad |= ismc_nn5_step(&c5, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, &o5) != ISMC_NN_STATUS_OK;
    bad |= ismc_nn3_state(&c3, &t3) != ISMC_NN_STATUS_OK;
    bad |= ismc_nn5_state(&c5, &t5) != ISMC_NN_STATUS_OK;
    bad |= ismc_nn3_reset(&c3) != ISMC_NN_STATUS_OK;
    bad |= ismc_nn5_reset(&c5) != ISMC_NN_STATUS_OK;
    bad |= (o3.flags & ISMC_NN_FLAG_FAULT_INPUT) != 0;
    bad |= ismc_nn_status_text(ISMC_NN_STATUS_NULL_POINTER)[0] == '\0';
    return bad;
}
"#,
    )
    .expect("write the test source");
    let include = crate_dir().join("include");
    let out = Command::new(compiler)
        .arg(format!("-std={std}"))
        .args([
            "-Wall",
            "-Wextra",
            "-Werror",
            "-pedantic",
            "-Wconversion",
            "-Wshadow",
        ])
        .args(["-Wcast-align", "-Wsign-conversion"])
        .args(if ext == "c" {
            &["-Wstrict-prototypes", "-Wmissing-prototypes"][..]
        } else {
            &[]
        })
        .args(["-c", "-o"])
        .arg(dir.join(format!("use_header_{ext}.o")))
        .arg("-I")
        .arg(&include)
        .arg(&src)
        .output()
        .unwrap_or_else(|e| panic!("cannot run {compiler}: {e}"));
    assert!(
        out.status.success(),
        "{compiler} -std={std} rejects the header:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A fresh folder under the target directory's tmp (cargo sets CARGO_TARGET_TMPDIR for tests).
fn tempfile_dir() -> PathBuf {
    static N: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
    let n = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("ismc-nn-c-header-{}-{n}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("create a temporary folder");
    dir
}

#[test]
fn header_compiles_as_c99() {
    compile("gcc", "c99", "c");
}

/// clang's `-Wconversion` includes `-Wsign-conversion`, and a C enum without negative values
/// is `unsigned int` to it: a status passed on as it came (`IsmcNnStatus status = ...;
/// ismc_nn_status_text(status)`) must not be a signedness change.
#[test]
fn header_compiles_with_clang_as_c99() {
    compile("clang", "c99", "c");
}

#[test]
fn header_compiles_with_clang_as_cpp17() {
    compile("clang++", "c++17", "cpp");
}

#[test]
fn header_compiles_as_c89() {
    compile("gcc", "c89", "c");
}

#[test]
fn header_compiles_as_c11() {
    compile("gcc", "c11", "c");
}

#[test]
fn header_compiles_as_cpp() {
    compile("g++", "c++11", "cpp");
}

#[test]
fn header_compiles_as_cpp98() {
    compile("g++", "c++98", "cpp");
}

#[test]
fn header_compiles_as_cpp17() {
    compile("g++", "c++17", "cpp");
}

/// `make no-panic` (firmware/c-demo) checks every entry point of the header: its list names
/// each function the header declares.
#[test]
fn the_no_panic_check_covers_every_entry_point() {
    let h = std::fs::read_to_string(header_path()).expect("the header is checked in");
    let makefile = std::fs::read_to_string(crate_dir().join("../../firmware/c-demo/Makefile"))
        .expect("firmware/c-demo/Makefile");
    let listed = makefile
        .split("ENTRY_POINTS :=")
        .nth(1)
        .expect("ENTRY_POINTS in the Makefile")
        .split("\n\n")
        .next()
        .unwrap_or_default()
        .replace('\\', " ");
    let listed: Vec<&str> = listed.split_whitespace().collect();
    // declarations start at the line's start: `IsmcNnStatus ismc_nn3_init(`,
    // `const char *ismc_nn_status_text(`
    let declared: Vec<&str> = h
        .lines()
        .filter(|l| !l.starts_with([' ', '*', '/', '#']))
        .filter_map(|l| l.find("ismc_nn").map(|at| &l[at..]))
        .filter_map(|rest| rest.split_once('(').map(|(name, _)| name))
        .filter(|name| name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'))
        .collect();
    assert_eq!(declared.len(), 16, "{declared:?}");
    for name in declared {
        assert!(listed.contains(&name), "{name} is not in ENTRY_POINTS");
    }
}
