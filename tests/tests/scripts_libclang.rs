//! The test command's libclang detection (scripts/has-libclang.sh), on fake machine states: Debian installs
//! `libclang-cpp.so.<n>` with other LLVM packages, which bindgen cannot use; only libclang itself counts.
use std::path::Path;
use std::process::Command;

fn detects(files: &[&str]) -> bool {
    let root = tempfile::tempdir().unwrap();
    for f in files {
        let p = root.path().join(f);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(&p, b"").unwrap();
    }
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scripts/has-libclang.sh");
    let status = Command::new("bash").arg(&script).arg(root.path()).status().unwrap();
    match status.code() {
        Some(0) => true,
        Some(1) => false,
        other => panic!("has-libclang.sh exited with {other:?}"),
    }
}

#[test]
fn libclang_cpp_alone_is_not_libclang() {
    assert!(!detects(&["usr/lib/llvm-14/lib/libclang-cpp.so.14", "usr/lib/x86_64-linux-gnu/libclang-cpp.so.14"]));
    assert!(!detects(&[]));
}

#[test]
fn libclang_in_any_form_bindgen_loads_is_found() {
    assert!(detects(&["usr/lib/llvm-14/lib/libclang.so"]));
    assert!(detects(&["usr/lib/llvm-14/lib/libclang.so.1"]));
    assert!(detects(&["usr/lib/x86_64-linux-gnu/libclang-14.so.1"]));
    assert!(detects(&["usr/lib/x86_64-linux-gnu/libclang-cpp.so.14", "usr/lib/x86_64-linux-gnu/libclang-14.so"]));
}
