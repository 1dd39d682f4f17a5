//! `walkmimic qp`: the QP solver of `walkmimic_core::qp` on problems stored
//! in the qpsolvers / qpbenchmark `.npz` layout.
//!
//! An `.npz` holds the arrays `P, q, G, h, A, b, lb, ub` of
//! `minimise ½ xᵀPx + qᵀx  s.t.  Gx ≤ h, Ax = b, lb ≤ x ≤ ub`; an absent part
//! is stored as a pickled `None` (a 0-d object array), which is the only
//! pickle this reader accepts. The problem maps to the solver's form with
//! `H = (P + Pᵀ)/2`, `f = q`, `A_eq = A`, and `G` as rows with `l = -inf`.
use super::CliResult;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::time::Instant;
use walkmimic_core::qp::{Problem, Settings, Status, Workspace};

/// Variable capacity of the command line's solver instance.
pub const CAP_N: usize = 128;
/// Equality capacity of the command line's solver instance.
pub const CAP_ME: usize = 128;
/// General-row capacity of the command line's solver instance.
pub const CAP_MI: usize = 512;
/// The problem type the command line fills.
pub type CliProblem = Problem<CAP_N, CAP_ME, CAP_MI>;
/// The workspace type the command line solves with.
pub type CliWorkspace = Workspace<CAP_N, CAP_ME, CAP_MI>;

/// Arguments of `walkmimic qp`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    command: QpCommand,
}

#[derive(clap::Subcommand, Debug)]
enum QpCommand {
    /// Solve one problem; print the status, objective, x, iterations and
    /// the median time of 100 repeated cold solves.
    Solve {
        /// The problem (`.npz`, qpbenchmark layout).
        file: PathBuf,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
        /// Iteration cap (default: the solver's default).
        #[arg(long)]
        max_iter: Option<u32>,
    },
    /// Solve every `.npz` in a directory and print a table.
    Bench {
        /// The directory.
        dir: PathBuf,
    },
}

/// A dense array read from an `.npz`: shape and row-major values.
#[derive(Clone, Debug, PartialEq)]
pub struct Dense {
    /// Rows (1 for a vector).
    pub rows: usize,
    /// Columns (the length, for a vector).
    pub cols: usize,
    /// Row-major values.
    pub data: Vec<f64>,
}

/// A QP in the qpbenchmark layout; absent parts are `None`.
#[derive(Clone, Debug, PartialEq)]
pub struct NpzQp {
    /// Cost matrix `P` (n × n).
    pub p: Dense,
    /// Cost vector `q` (n).
    pub q: Dense,
    /// Inequality rows `G` and right-hand side `h` (`Gx ≤ h`).
    pub g: Option<(Dense, Dense)>,
    /// Equality rows `A` and right-hand side `b`.
    pub a: Option<(Dense, Dense)>,
    /// Lower bounds.
    pub lb: Option<Dense>,
    /// Upper bounds.
    pub ub: Option<Dense>,
}

impl NpzQp {
    /// Number of variables.
    pub fn n(&self) -> usize {
        self.q.data.len()
    }
}

/// Parses one `.npy` member: `Ok(None)` for a pickled `None`.
fn parse_npy(name: &str, bytes: &[u8]) -> Result<Option<Dense>, String> {
    // Header: magic, version, header length, then a Python dict literal.
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err(format!("{name}: not an .npy array"));
    }
    let (hlen, start) = match bytes[6] {
        1 => (usize::from(u16::from_le_bytes([bytes[8], bytes[9]])), 10),
        2 | 3 if bytes.len() >= 12 => (
            u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
            12,
        ),
        v => return Err(format!("{name}: .npy version {v} not supported")),
    };
    let header = bytes
        .get(start..start + hlen)
        .map(String::from_utf8_lossy)
        .ok_or_else(|| format!("{name}: truncated .npy header"))?;
    if header.contains("'|O'") {
        // Only a 0-d object array holding None: ... EMPTY_LIST [memo] NONE APPEND.
        let payload = &bytes[start + hlen..];
        let is_none = header.contains("'shape': ()") && pickled_none(payload);
        return if is_none {
            Ok(None)
        } else {
            Err(format!(
                "{name}: an object array other than None (e.g. a sparse matrix) is not supported"
            ))
        };
    }
    let npy = npyz::NpyFile::new(bytes).map_err(|e| format!("{name}: {e}"))?;
    let shape: Vec<usize> = npy.shape().iter().map(|&d| d as usize).collect();
    let fortran = npy.order() == npyz::Order::Fortran;
    let data: Vec<f64> = npy
        .into_vec::<f64>()
        .map_err(|e| format!("{name}: {e} (expected float64 values)"))?;
    let (rows, cols) = match shape.as_slice() {
        [] => (1, 1),
        [c] => (1, *c),
        [r, c] => (*r, *c),
        s => {
            return Err(format!(
                "{name}: {}-dimensional array not supported",
                s.len()
            ));
        }
    };
    let data = if fortran && rows > 1 {
        let mut t = vec![0.0; rows * cols];
        for i in 0..rows {
            for j in 0..cols {
                t[i * cols + j] = data[j * rows + i];
            }
        }
        t
    } else {
        data
    };
    if data.len() != rows * cols {
        return Err(format!("{name}: {} values for shape {shape:?}", data.len()));
    }
    Ok(Some(Dense { rows, cols, data }))
}

/// Whether a pickle stream's object list is `[None]` (numpy's 0-d object
/// array state ends with `EMPTY_LIST, [BINPUT k | LONG_BINPUT k | MEMOIZE],
/// NONE, APPEND`).
fn pickled_none(p: &[u8]) -> bool {
    p.windows(5)
        .any(|w| w[0] == b']' && w[1] == b'q' && w[3] == b'N' && w[4] == b'a')
        || p.windows(3).any(|w| w == [b']', 0x94, b'N'])
        || p.windows(8)
            .any(|w| w[0] == b']' && w[1] == b'r' && w[6] == b'N' && w[7] == b'a')
}

/// Reads a qpbenchmark `.npz` problem.
pub fn read_npz(path: &Path) -> Result<NpzQp, String> {
    let shown = path.display();
    let mut ar = npyz::npz::NpzArchive::open(path).map_err(|e| format!("{shown}: {e}"))?;
    let mut get = |key: &str| -> Result<Option<Dense>, String> {
        let zip = ar.zip_archive();
        let mut file = match zip.by_name(&format!("{key}.npy")) {
            Ok(f) => f,
            Err(_) => return Ok(None),
        };
        let mut bytes = Vec::new();
        file.read_to_end(&mut bytes)
            .map_err(|e| format!("{shown}: {key}: {e}"))?;
        parse_npy(&format!("{shown}: {key}"), &bytes)
    };
    let p = get("P")?.ok_or_else(|| format!("{shown}: no P"))?;
    let q = get("q")?.ok_or_else(|| format!("{shown}: no q"))?;
    let g = get("G")?;
    let h = get("h")?;
    let a = get("A")?;
    let b = get("b")?;
    let lb = get("lb")?;
    let ub = get("ub")?;
    let n = q.data.len();
    if p.rows != n || p.cols != n {
        return Err(format!(
            "{shown}: P is {}x{}, q has {n} entries",
            p.rows, p.cols
        ));
    }
    let pair = |m: Option<Dense>, r: Option<Dense>, what: &str| match (m, r) {
        (None, None) => Ok(None),
        (Some(m), Some(r)) => {
            if m.cols != n || r.data.len() != m.rows {
                Err(format!(
                    "{shown}: {what} is {}x{} with {} right-hand sides, n = {n}",
                    m.rows,
                    m.cols,
                    r.data.len()
                ))
            } else {
                Ok(Some((m, r)))
            }
        }
        _ => Err(format!(
            "{shown}: {what}: matrix and right-hand side must both be given"
        )),
    };
    let g = pair(g, h, "G/h")?;
    let a = pair(a, b, "A/b")?;
    for (v, what) in [(&lb, "lb"), (&ub, "ub")] {
        if let Some(v) = v
            && v.data.len() != n
        {
            return Err(format!(
                "{shown}: {what} has {} entries, n = {n}",
                v.data.len()
            ));
        }
    }
    Ok(NpzQp { p, q, g, a, lb, ub })
}

/// Fills `out` from `qp`; an error names the size that exceeds the
/// capacity.
pub fn to_problem<const N: usize, const ME: usize, const MI: usize>(
    qp: &NpzQp,
    out: &mut Problem<N, ME, MI>,
) -> Result<(), String> {
    let n = qp.n();
    let me = qp.a.as_ref().map_or(0, |(a, _)| a.rows);
    let mi = qp.g.as_ref().map_or(0, |(g, _)| g.rows);
    if n > N || me > ME || mi > MI {
        return Err(format!(
            "problem of n = {n}, {me} equalities, {mi} inequalities exceeds the capacity \
             {N}, {ME}, {MI}"
        ));
    }
    *out = Problem::new();
    out.n = n;
    out.me = me;
    out.mi = mi;
    for i in 0..n {
        for j in 0..n {
            out.h[i][j] = 0.5 * (qp.p.data[i * n + j] + qp.p.data[j * n + i]);
        }
        out.f[i] = qp.q.data[i];
    }
    if let Some((a, b)) = &qp.a {
        for i in 0..me {
            out.a_eq[i][..n].copy_from_slice(&a.data[i * n..(i + 1) * n]);
            out.b_eq[i] = b.data[i];
        }
    }
    if let Some((g, h)) = &qp.g {
        for i in 0..mi {
            out.a[i][..n].copy_from_slice(&g.data[i * n..(i + 1) * n]);
            out.u[i] = h.data[i];
            out.l[i] = f64::NEG_INFINITY;
        }
    }
    if let Some(lb) = &qp.lb {
        out.lb[..n].copy_from_slice(&lb.data);
    }
    if let Some(ub) = &qp.ub {
        out.ub[..n].copy_from_slice(&ub.data);
    }
    Ok(())
}

/// The variant name of a status (`"Optimal"`, `"Infeasible"`, ...).
pub fn status_name(s: &Status) -> &'static str {
    match s {
        Status::Optimal => "Optimal",
        Status::IterationLimit => "IterationLimit",
        Status::Infeasible => "Infeasible",
        Status::Cycling => "Cycling",
        Status::NotPositiveDefinite { .. } => "NotPositiveDefinite",
        Status::InvalidInput(_) => "InvalidInput",
        Status::InvalidSettings(_) => "InvalidSettings",
        Status::NumericalFailure => "NumericalFailure",
    }
}

/// Result of [`solve_file`].
#[derive(Clone, Debug)]
pub struct FileResult {
    /// The status.
    pub status: Status,
    /// Objective at x.
    pub objective: f64,
    /// The solution.
    pub x: Vec<f64>,
    /// Iterations.
    pub iterations: u32,
    /// Median of 100 cold solves, microseconds.
    pub solve_us: f64,
    /// Sizes (n, me, mi).
    pub sizes: (usize, usize, usize),
}

/// Reads, solves (cold) once for the answer, then 100 more times for the
/// median time. The large command-line instance is built on a thread of its
/// own with a big stack (a debug build constructs it on the stack before
/// boxing it).
pub fn solve_file(path: &Path, max_iter: Option<u32>) -> Result<FileResult, String> {
    let path = path.to_path_buf();
    std::thread::Builder::new()
        .name("qp-solve".into())
        .stack_size(64 << 20)
        .spawn(move || solve_file_here(&path, max_iter))
        .map_err(|e| format!("cannot start the solver thread: {e}"))?
        .join()
        .map_err(|_| "the solver thread panicked".to_string())?
}

fn solve_file_here(path: &Path, max_iter: Option<u32>) -> Result<FileResult, String> {
    let qp = read_npz(path)?;
    let mut p: Box<CliProblem> = Box::default();
    to_problem(&qp, &mut p)?;
    let mut ws: Box<CliWorkspace> = Box::default();
    let mut s = Settings {
        warm_start: false,
        ..Settings::default()
    };
    if let Some(m) = max_iter {
        s.max_iter = m;
    }
    s.validate().map_err(|e| e.to_string())?;
    let sol = ws.solve(&p, &s);
    let x = ws.x().to_vec();
    let mut times = Vec::with_capacity(100);
    for _ in 0..100 {
        let t = Instant::now();
        let r = ws.solve(&p, &s);
        times.push(t.elapsed().as_secs_f64() * 1e6);
        std::hint::black_box(r);
    }
    times.sort_by(f64::total_cmp);
    let solve_us = 0.5 * (times[49] + times[50]);
    Ok(FileResult {
        status: sol.status,
        objective: sol.objective,
        x,
        iterations: sol.iterations,
        solve_us,
        sizes: (p.n, p.me, p.mi),
    })
}

/// Runs `walkmimic qp`.
pub fn run(args: Args) -> CliResult {
    match args.command {
        QpCommand::Solve {
            file,
            json,
            max_iter,
        } => {
            let r = solve_file(&file, max_iter)?;
            if json {
                let v = serde_json::json!({
                    "status": status_name(&r.status),
                    "objective": finite_or_null(r.objective),
                    "x": r.x.iter().map(|&v| finite_or_null(v)).collect::<Vec<_>>(),
                    "iterations": r.iterations,
                    "solve_us": r.solve_us,
                });
                println!("{v}");
            } else {
                println!(
                    "{}: {} (n = {}, {} equalities, {} inequalities)",
                    file.display(),
                    status_name(&r.status),
                    r.sizes.0,
                    r.sizes.1,
                    r.sizes.2
                );
                if let Status::InvalidInput(e) = r.status {
                    println!("  invalid input: {e:?}");
                }
                println!("  objective  {:.12e}", r.objective);
                println!("  iterations {}", r.iterations);
                println!(
                    "  solve      {:.2} us (median of 100 cold solves)",
                    r.solve_us
                );
                println!("  x          {:?}", r.x);
            }
            Ok(())
        }
        QpCommand::Bench { dir } => {
            let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
                .map_err(|e| format!("{}: {e}", dir.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "npz"))
                .collect();
            files.sort();
            if files.is_empty() {
                return Err(format!("{}: no .npz files", dir.display()).into());
            }
            println!(
                "{:<24} {:>5} {:>5} {:>5} {:<16} {:>22} {:>6} {:>10}",
                "problem", "n", "me", "mi", "status", "objective", "iters", "median us"
            );
            let mut failed = 0;
            for f in &files {
                let name = f
                    .file_stem()
                    .map_or_else(String::new, |s| s.to_string_lossy().into());
                match solve_file(f, None) {
                    Ok(r) => println!(
                        "{:<24} {:>5} {:>5} {:>5} {:<16} {:>22.12e} {:>6} {:>10.2}",
                        name,
                        r.sizes.0,
                        r.sizes.1,
                        r.sizes.2,
                        status_name(&r.status),
                        r.objective,
                        r.iterations,
                        r.solve_us
                    ),
                    Err(e) => {
                        failed += 1;
                        println!("{name:<24} error: {e}");
                    }
                }
            }
            if failed > 0 {
                return Err(
                    format!("{failed} of {} problems could not be read", files.len()).into(),
                );
            }
            Ok(())
        }
    }
}

fn finite_or_null(v: f64) -> serde_json::Value {
    if v.is_finite() {
        serde_json::Value::from(v)
    } else {
        serde_json::Value::Null
    }
}
