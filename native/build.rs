//! Stamps the extension with a CRC-32 of its own source (Cargo.toml and src/**/*.rs, in sorted path order), so
//! the Python side (runtime/core.py) can tell an extension built from older source than the checkout holds
//! (an editable install is not rebuilt by `git pull`) and fall back to the Python core with a notice.

use std::fs;
use std::path::{Path, PathBuf};

fn rs_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = fs::read_dir(dir).map(|d| d.flatten().map(|e| e.path()).collect()).unwrap_or_default();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rs_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

fn crc32(mut crc: u32, data: &[u8]) -> u32 {
    crc = !crc;
    for &b in data {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = if crc & 1 != 0 { (crc >> 1) ^ 0xEDB8_8320 } else { crc >> 1 };
        }
    }
    !crc
}

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let mut files = vec![root.join("Cargo.toml")];
    rs_files(&root.join("src"), &mut files);
    let mut rel: Vec<(String, PathBuf)> = files
        .into_iter()
        .map(|p| (p.strip_prefix(&root).unwrap().to_string_lossy().replace('\\', "/"), p))
        .collect();
    rel.sort();
    let mut crc = 0u32;
    for (name, path) in &rel {
        crc = crc32(crc, name.as_bytes());
        crc = crc32(crc, b"\0");
        crc = crc32(crc, &fs::read(path).unwrap());
        crc = crc32(crc, b"\0");
    }
    println!("cargo:rustc-env=TACTIC_NATIVE_SOURCE_CRC={crc:08x}");
    // every file and folder by name: a folder alone did not rerun this script after files came in by git
    for (name, _) in &rel {
        println!("cargo:rerun-if-changed={name}");
    }
    let mut dirs = vec![root.join("src")];
    while let Some(d) = dirs.pop() {
        println!("cargo:rerun-if-changed={}", d.strip_prefix(&root).unwrap().to_string_lossy());
        if let Ok(rd) = fs::read_dir(&d) {
            dirs.extend(rd.flatten().map(|e| e.path()).filter(|p| p.is_dir()));
        }
    }
}
