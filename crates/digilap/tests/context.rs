//! Contexts on a real volume: every phase of the bunny-128 pipeline (55 262 surfels) reports
//! monotone progress, runs on the context's threads, and stops within 0.5 s when the callback
//! asks — measured and printed per phase (`cargo test --test context -- --nocapture`).

use digilap::operators::{KernelEvaluation, KernelOperator};
use digilap::spectral::{dense_eigenpairs, smallest_eigenpairs, EigenOptions};
use digilap::{
    Adjacency, Context, DigitalSurface, Error, IiMethod, IntegralInvariant, LaplaceOperator,
    NormalField, SurfelMeasures, Volume,
};
use std::path::PathBuf;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// The tests measure latencies and CPU time: one at a time (cargo runs tests in parallel).
static SERIAL: Mutex<()> = Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../data")
        .join(name)
}

/// What a run reported: fractions, stages, and when the callback asked to stop.
#[derive(Default)]
struct Log {
    fractions: Vec<f64>,
    stages: Vec<String>,
    asked: Option<Instant>,
}

/// Runs `work` in `ctx`, cancelling at the `cancel_at`-th report (0: never). Returns the
/// result, the log and, when cancelled, the latency from the request to the return.
fn run<T: Send>(
    ctx: &Context,
    cancel_at: usize,
    work: impl FnOnce() -> digilap::Result<T> + Send,
) -> (digilap::Result<T>, Log, Option<Duration>) {
    let mut log = Log::default();
    let result = ctx.run(
        "test",
        &mut |fraction, stage| {
            log.fractions.push(fraction);
            log.stages.push(stage.to_string());
            if cancel_at > 0 && log.fractions.len() >= cancel_at {
                log.asked.get_or_insert_with(Instant::now);
                return false;
            }
            true
        },
        work,
    );
    let latency = log.asked.map(|t| t.elapsed());
    (result, log, latency)
}

/// Runs a phase to its end (checking its progress), then again cancelled 0.1 s into it (at
/// the start when it takes less); the cancelled run must return `Cancelled` within 0.5 s.
fn phase<T: Send>(
    ctx: &Context,
    name: &str,
    work: impl Fn() -> digilap::Result<T> + Send + Sync,
) -> T {
    let started = Instant::now();
    let (result, log, _) = run(ctx, 0, &work);
    let seconds = started.elapsed().as_secs_f64();
    let value = result.unwrap_or_else(|e| panic!("{name}: {e}"));
    assert_eq!(log.fractions.first(), Some(&0.0), "{name}");
    assert_eq!(log.fractions.last(), Some(&1.0), "{name}");
    assert!(
        log.fractions.windows(2).all(|w| w[0] <= w[1]),
        "{name}: {:?}",
        log.fractions
    );
    // A report every 40 ms: at least one per 100 ms of work.
    assert!(
        log.fractions.len() as f64 >= seconds / 0.1,
        "{name}: {} reports in {seconds:.2} s",
        log.fractions.len()
    );
    let cancel_at = if seconds > 0.3 { 3 } else { 1 };
    let (cancelled, _, latency) = run(ctx, cancel_at, &work);
    assert!(matches!(cancelled, Err(Error::Cancelled)), "{name}");
    let latency = latency.unwrap();
    println!(
        "{name:<22} {seconds:>6.2} s, {:>3} reports; cancelled at report {cancel_at}: stopped \
         {:>5.1} ms after the request",
        log.fractions.len(),
        latency.as_secs_f64() * 1e3
    );
    assert!(latency < Duration::from_millis(500), "{name}: {latency:?}");
    value
}

#[test]
fn every_phase_of_the_bunny_128_pipeline_reports_and_cancels_within_half_a_second() {
    let _serial = serial();
    let ctx = Context::new(2).unwrap();
    let volume = phase(&ctx, "reading", || Volume::read_vol(data("bunny-128.vol")));
    let surface = phase(&ctx, "surface", || {
        DigitalSurface::extract(volume.clone(), Adjacency::Interior)
    });
    assert_eq!(surface.len(), 55_262);
    let ii = IntegralInvariant {
        radius: 6.0,
        ..IntegralInvariant::dgtal(1.0).unwrap()
    };
    let normals = phase(&ctx, "normals (II r = 6)", || {
        NormalField::integral_invariant(&surface, &ii)
    });
    let by_fft = IntegralInvariant {
        method: IiMethod::Fft,
        ..ii
    };
    let fft_normals = phase(&ctx, "normals (II by FFT)", || {
        NormalField::integral_invariant(&surface, &by_fft)
    });
    assert_eq!(fft_normals.as_slice(), normals.as_slice());
    let measures = phase(&ctx, "measures", || SurfelMeasures::new(&surface, &normals));
    let fast = KernelEvaluation::Fast { tolerance: 1e-9 };
    let op = phase(&ctx, "operator (t = 3)", || {
        KernelOperator::heat(&surface, &measures, 3.0, fast)
    });
    let u: Vec<f64> = surface.centroids().iter().map(|p| p[2]).collect();
    let mut lu = vec![0.0; u.len()];
    phase(&ctx, "apply", || op.apply(&u, &mut lu.clone()));
    op.apply(&u, &mut lu).unwrap();
    let g0: Vec<f64> = (0..u.len()).map(|i| f64::from(i == 0)).collect();
    // Long phases (4 to 300 s): cancelled only, 0.3 s in. The brick digitization of a sphere
    // at h = 1/2000 (a 4000³ box, 50 million surfels) stops its classification too.
    let fine = digilap::Digitization::step(1.0 / 2000.0).by_bricks();
    let long: [(&str, &(dyn Fn() -> digilap::Result<()> + Sync)); 5] = [
        ("digitization by bricks", &|| {
            digilap::digitize(&digilap::shape::Sphere::unit(), &fine).map(|_| ())
        }),
        ("diffusion step", &|| {
            digilap::diffusion::implicit_step(&op, &g0, 30.0, 1e-10, 10_000).map(|_| ())
        }),
        ("geodesic", &|| {
            let options = digilap::geodesic::GeodesicOptions::default();
            digilap::geodesic::heat_method(&op, normals.as_slice(), &[0], &options).map(|_| ())
        }),
        ("eigenpairs (k = 100)", &|| {
            smallest_eigenpairs(&op, 100, &EigenOptions::default()).map(|_| ())
        }),
        ("matrix (CSR)", &|| op.to_csr(0.0).map(|_| ())),
    ];
    for (name, work) in long {
        let cancel_at = 8;
        let (result, log, latency) = run(&ctx, cancel_at, work);
        assert!(matches!(result, Err(Error::Cancelled)), "{name}");
        assert!(log.fractions.windows(2).all(|w| w[0] <= w[1]), "{name}");
        let latency = latency.unwrap();
        println!(
            "{name:<22} cancelled at report {cancel_at} ({}, {:.3}): stopped {:>5.1} ms after \
             the request",
            log.stages.last().unwrap(),
            log.fractions.last().unwrap(),
            latency.as_secs_f64() * 1e3
        );
        assert!(latency < Duration::from_millis(500), "{name}: {latency:?}");
    }
    // The context is still usable, and a cancelled call left nothing behind.
    let (again, _, _) = run(&ctx, 0, || {
        let mut out = vec![0.0; u.len()];
        op.apply(&u, &mut out).map(|_| out)
    });
    assert_eq!(again.unwrap(), lu);
}

#[test]
fn the_dense_eigensolver_cancels_in_each_of_its_phases() {
    let _serial = serial();
    let volume = Volume::read_vol(data("bunny-32.vol")).unwrap();
    let surface = DigitalSurface::extract(volume, Adjacency::Interior).unwrap();
    let measures = SurfelMeasures::new(&surface, &NormalField::trivial(&surface)).unwrap();
    let op = KernelOperator::heat(&surface, &measures, 3.0, KernelEvaluation::Exact).unwrap();
    let ctx = Context::new(2).unwrap();
    let (full, log, _) = run(&ctx, 0, || dense_eigenpairs(&op, Some(10), 0.0, 10));
    full.unwrap();
    let mut stages: Vec<String> = log.stages.clone();
    stages.dedup();
    println!(
        "dense n = {}: {} reports, stages {stages:?}",
        op.len(),
        log.fractions.len()
    );
    assert!(log.fractions.windows(2).all(|w| w[0] <= w[1]));
    // Cancel at each report in turn (the first few), each within 0.5 s.
    for at in 1..log.fractions.len().min(12) {
        let (cancelled, log, latency) = run(&ctx, at, || dense_eigenpairs(&op, Some(10), 0.0, 10));
        assert!(matches!(cancelled, Err(Error::Cancelled)), "report {at}");
        let latency = latency.unwrap();
        assert!(
            latency < Duration::from_millis(500),
            "{}: {latency:?}",
            log.stages.last().unwrap()
        );
    }
}

#[test]
fn contexts_run_on_their_own_number_of_threads() {
    let _serial = serial();
    let volume = Volume::read_vol(data("bunny-64.vol")).unwrap();
    let surface = DigitalSurface::extract(volume, Adjacency::Interior).unwrap();
    let ii = IntegralInvariant {
        radius: 6.0,
        ..IntegralInvariant::dgtal(1.0).unwrap()
    };
    let mut results = Vec::new();
    for threads in [1, 2] {
        let ctx = Context::new(threads).unwrap();
        let (seen, _, _) = run(&ctx, 0, || Ok(rayon::current_num_threads()));
        assert_eq!(seen.unwrap(), threads);
        // CPU time over wall time of the work: about 1 with one thread.
        let cpu = cpu_seconds();
        let wall = Instant::now();
        // Five estimates: enough work (~0.5 s) that the pool's start and the calling thread's
        // progress loop do not count.
        let (normals, _, _) = run(&ctx, 0, || {
            for _ in 0..4 {
                NormalField::integral_invariant(&surface, &ii)?;
            }
            NormalField::integral_invariant(&surface, &ii)
        });
        let ratio = (cpu_seconds() - cpu) / wall.elapsed().as_secs_f64();
        println!("{threads} thread(s): CPU time / wall time = {ratio:.2}");
        if threads == 1 {
            assert!(ratio < 1.3, "{ratio}");
        }
        results.push(normals.unwrap());
    }
    assert_eq!(results[0].as_slice(), results[1].as_slice());
}

/// CPU time of this process (user + system), from /proc/self/stat (Linux).
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap();
    let fields: Vec<&str> = stat[stat.rfind(')').unwrap() + 2..].split(' ').collect();
    let ticks: f64 = fields[11].parse::<f64>().unwrap() + fields[12].parse::<f64>().unwrap();
    ticks / 100.0
}

#[test]
fn a_memory_budget_refuses_large_volumes_before_allocating() {
    // Serial: another test measures this process' CPU time.
    let _serial = serial();
    let ctx = Context::with_memory_budget(1, 1 << 20).unwrap();
    let sphere = digilap::parse_shape("sphere").unwrap();
    let (result, _, _) = run(&ctx, 0, || {
        digilap::digitize(sphere.as_ref(), &digilap::Digitization::step(0.01))
    });
    match result {
        Err(Error::TooLarge(message)) => {
            assert!(message.contains("budget"), "{message}");
            println!("{message}");
        }
        other => panic!("{:?}", other.map(|v| v.dims())),
    }
}

#[test]
fn a_memory_budget_refuses_the_ii_fft_spectra_and_auto_falls_back_to_the_exact_path() {
    // Serial: another test measures this process' CPU time.
    let _serial = serial();
    let ctx = Context::with_memory_budget(1, 1 << 20).unwrap();
    let sphere = digilap::parse_shape("sphere").unwrap();
    let volume = digilap::digitize(sphere.as_ref(), &digilap::Digitization::step(0.05)).unwrap();
    let surface = DigitalSurface::extract(volume, Adjacency::Interior).unwrap();
    let ii = IntegralInvariant::dgtal(0.05).unwrap();
    let plan = ii.plan(&surface).unwrap();
    assert!(plan.fft_bytes > 1 << 20, "{plan:?}");
    let fft = IntegralInvariant {
        method: IiMethod::Fft,
        ..ii
    };
    let (result, _, _) = run(&ctx, 0, || NormalField::integral_invariant(&surface, &fft));
    match result {
        Err(Error::TooLarge(message)) => {
            let needed = format!("needs {} bytes", plan.fft_bytes);
            assert!(message.contains(&needed), "{message}");
            assert!(message.contains("budget of 1048576 bytes"), "{message}");
        }
        other => panic!("{:?}", other.map(|n| n.len())),
    }
    for method in [IiMethod::Auto, IiMethod::Exact] {
        let ii = IntegralInvariant { method, ..ii };
        let (result, _, _) = run(&ctx, 0, || NormalField::integral_invariant(&surface, &ii));
        let unlimited = NormalField::integral_invariant(&surface, &fft).unwrap();
        assert_eq!(
            result.unwrap().as_slice(),
            unlimited.as_slice(),
            "{method:?}"
        );
    }
}
