//! A seeded mutation fuzzer on stable Rust: `mutate TARGET SECONDS [SEED]`.
//!
//! Starts from the seed corpus `fuzz/corpus/TARGET/` (and earlier finds in
//! `fuzz/corpus-found/TARGET/`, not committed), mutates (bit flips, interesting bytes and
//! numbers, insertions, deletions, duplications, splices), runs the target and catches
//! panics. Guidance without instrumentation: an input whose outcome signature (see the
//! targets in src/lib.rs) is new joins the pool and is saved to `corpus-found/`. A panicking
//! input is written to `fuzz/artifacts/TARGET/crash-HASH` with its message; the run goes on
//! and the exit code is 1 if anything crashed. Prints one summary line:
//! `TARGET: N execs (R/s), P inputs in the pool, S signatures, C crashes`.

use std::collections::HashSet;
use std::panic;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        // xorshift64*
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545F4914F6CDD1D)
    }

    fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.next() % n as u64) as usize
        }
    }
}

const INTERESTING_BYTES: &[u8] = &[0, 1, 0x7f, 0x80, 0xff, b'0', b'1', b'9', b'-', b'.', b'e', b' ', b'\n', b'\r', b'\t', b'#', b'/'];
const INTERESTING_TEXT: &[&str] = &[
    "0", "-1", "1", "2", "3", "255", "256", "65536", "4294967295", "4294967296", "18446744073709551616",
    "9223372036854775807", "-2147483648", "1e308", "-1e308", "1e-320", "nan", "NaN", "inf", "-inf", "-0", "0.5",
    "1e400", "\n", " ", "end_header\n", "facet normal 0 0 0\n", "vertex 0 0 0\n", "f 1 2 3\n", "v 0 0 0\n",
    "element vertex 3\n", "property float x\n", "format binary_little_endian 1.0\n", "OFF\n", "solid x\n",
    "XDIM=", "TYPE=float\n", "PIXSIZE=64 bits\n", "##}\n", "sizes: ", "encoding: gzip\n", "type: double\n",
    "dimension: 3\n", "--implicit", "--input", "--image", "--facet-size", "--out", "--msh-binary", "--seed",
    "--max-vertices", "--iso", "--inside", "--weld", "mesh", "delaunay", "x.msh", "a.off:1,0", "\0",
];

fn mutate(r: &mut Rng, input: &[u8], pool: &[Vec<u8>]) -> Vec<u8> {
    let mut v = input.to_vec();
    let n = 1 + r.below(8);
    for _ in 0..n {
        let len = v.len();
        match r.below(10) {
            0 if len > 0 => {
                let i = r.below(len);
                v[i] ^= 1 << r.below(8);
            }
            1 if len > 0 => {
                let i = r.below(len);
                v[i] = INTERESTING_BYTES[r.below(INTERESTING_BYTES.len())];
            }
            2 if len > 0 => {
                let i = r.below(len);
                v[i] = r.next() as u8;
            }
            3 => {
                let i = r.below(len + 1);
                let t = INTERESTING_TEXT[r.below(INTERESTING_TEXT.len())].as_bytes();
                v.splice(i..i, t.iter().copied());
            }
            4 if len > 0 => {
                // Replace a run of digits (a number in a text format) by an interesting one.
                let i = r.below(len);
                let mut j = i;
                while j < len && (v[j].is_ascii_digit() || v[j] == b'.' || v[j] == b'-') {
                    j += 1;
                }
                let t = INTERESTING_TEXT[r.below(20)].as_bytes();
                v.splice(i..j, t.iter().copied());
            }
            5 if len > 0 => {
                let i = r.below(len);
                let k = 1 + r.below((len - i).min(64));
                v.drain(i..i + k);
            }
            6 if len > 0 => {
                let i = r.below(len);
                let k = 1 + r.below((len - i).min(64));
                let chunk: Vec<u8> = v[i..i + k].to_vec();
                let at = r.below(len + 1);
                v.splice(at..at, chunk);
            }
            7 if !pool.is_empty() => {
                // Splice: our head, another input's tail.
                let o = &pool[r.below(pool.len())];
                let i = r.below(len + 1);
                let j = r.below(o.len() + 1);
                v.truncate(i);
                v.extend_from_slice(&o[j..]);
            }
            8 if len > 0 => {
                v.truncate(r.below(len));
            }
            9 if len >= 8 => {
                // An arbitrary 32- or 64-bit little-endian value (binary formats' counts).
                let i = r.below(len - 7);
                let vals = [0u64, u32::MAX as u64, u64::MAX, 1 << 31, 1 << 32, r.next(), (r.next() % 1000)];
                let x = vals[r.below(vals.len())];
                let w = if r.below(2) == 0 { 4 } else { 8 };
                v[i..i + w].copy_from_slice(&x.to_le_bytes()[..w]);
            }
            _ => {
                let i = r.below(len + 1);
                v.insert(i, r.next() as u8);
            }
        }
    }
    v.truncate(1 << 16);
    v
}

/// Inputs kept in memory (and in corpus-found/) at most.
const MAX_POOL: usize = 4096;

fn fnv(b: &[u8]) -> u64 {
    let mut h = 0xcbf29ce484222325u64;
    for &x in b {
        h = (h ^ x as u64).wrapping_mul(0x100000001b3);
    }
    h
}

fn read_dir(dir: &Path) -> Vec<Vec<u8>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir).map(|d| d.filter_map(|e| e.ok()).map(|e| e.path()).collect()).unwrap_or_default();
    files.sort();
    files.iter().filter(|p| p.is_file()).filter_map(|p| std::fs::read(p).ok()).collect()
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: mutate TARGET SECONDS [SEED] | mutate TARGET --replay FILE...   (targets: off stl obj ply inr nrrd gzip triangulation cli_options)";
    let (Some(name), Some(secs)) = (args.first(), args.get(1).and_then(|s| if s == "--replay" { Some(0.0) } else { s.parse::<f64>().ok() })) else {
        eprintln!("{usage}");
        std::process::exit(2);
    };
    let Some(target) = delmesh_fuzz::target(name) else {
        eprintln!("unknown target '{name}'; {usage}");
        std::process::exit(2);
    };
    if args[1] == "--replay" {
        // mutate TARGET --replay FILE...: runs the files, panics visible.
        for f in &args[2..] {
            let data = std::fs::read(f).expect("reading the input");
            println!("{f}: signature {:x}", target(&data));
        }
        return;
    }
    let seed: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(0x5eed);
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let found_dir = root.join("corpus-found").join(name);
    let crash_dir = root.join("artifacts").join(name);
    let mut pool = read_dir(&root.join("corpus").join(name));
    pool.extend(read_dir(&found_dir));
    if pool.is_empty() {
        pool.push(Vec::new());
    }
    // Panics are caught and recorded, not printed.
    let last_panic: Arc<Mutex<String>> = Arc::default();
    {
        let last = last_panic.clone();
        panic::set_hook(Box::new(move |info| {
            let loc = info.location().map(|l| format!("{}:{}", l.file(), l.line())).unwrap_or_default();
            let msg = info
                .payload()
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| info.payload().downcast_ref::<String>().cloned())
                .unwrap_or_default();
            *last.lock().unwrap() = format!("{msg} at {loc}");
        }));
    }
    let mut sigs: HashSet<u64> = HashSet::new();
    let mut crash_sites: HashSet<String> = HashSet::new();
    let mut crashes = 0usize;
    let run = |data: &[u8]| panic::catch_unwind(|| target(data));
    for p in pool.clone() {
        if let Ok(s) = run(&p) {
            sigs.insert(s);
        }
    }
    // Watchdog: an input that runs 10 s is a hang: saved as hang-HASH, and the run stops.
    let current: Arc<Mutex<(u64, Vec<u8>)>> = Arc::default();
    {
        let current = current.clone();
        let crash_dir = crash_dir.clone();
        let name = name.clone();
        std::thread::spawn(move || {
            let mut last = u64::MAX;
            loop {
                std::thread::sleep(Duration::from_secs(10));
                let (n, input) = current.lock().unwrap().clone();
                if n == last {
                    let _ = std::fs::create_dir_all(&crash_dir);
                    let path = crash_dir.join(format!("hang-{:016x}", fnv(&input)));
                    let _ = std::fs::write(&path, &input);
                    eprintln!("{name}: HANG (an input ran 10 s): input saved to {}", path.display());
                    std::process::exit(1);
                }
                last = n;
            }
        });
    }
    let mut r = Rng(seed | 1);
    let start = Instant::now();
    let deadline = Duration::from_secs_f64(secs);
    let mut execs = 0u64;
    let mut cur = pool[0].clone();
    while start.elapsed() < deadline {
        for _ in 0..64 {
            // Half the time a pool entry, else keep walking from the last mutant.
            if r.below(2) == 0 {
                cur = pool[r.below(pool.len())].clone();
            }
            let m = mutate(&mut r, &cur, &pool);
            execs += 1;
            {
                let mut c = current.lock().unwrap();
                c.0 = execs;
                c.1.clear();
                c.1.extend_from_slice(&m);
            }
            match run(&m) {
                Ok(s) => {
                    if sigs.insert(s) && pool.len() < MAX_POOL {
                        pool.push(m.clone());
                        let _ = std::fs::create_dir_all(&found_dir);
                        let _ = std::fs::write(found_dir.join(format!("{:016x}", fnv(&m))), &m);
                    }
                    cur = m;
                }
                Err(_) => {
                    crashes += 1;
                    let what = last_panic.lock().unwrap().clone();
                    let site = what.rsplit(" at ").next().unwrap_or("").to_string();
                    if crash_sites.insert(site) {
                        let _ = std::fs::create_dir_all(&crash_dir);
                        let path = crash_dir.join(format!("crash-{:016x}", fnv(&m)));
                        let _ = std::fs::write(&path, &m);
                        eprintln!("{name}: CRASH ({what}): input saved to {}", path.display());
                    }
                }
            }
        }
    }
    let dt = start.elapsed().as_secs_f64();
    println!(
        "{name}: {execs} execs ({:.0}/s), {} inputs in the pool, {} signatures, {crashes} crashes ({} distinct sites)",
        execs as f64 / dt.max(1e-9),
        pool.len(),
        sigs.len(),
        crash_sites.len()
    );
    if crashes > 0 {
        std::process::exit(1);
    }
}
