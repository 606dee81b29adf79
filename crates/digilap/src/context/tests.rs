use super::*;
use rayon::prelude::*;
use std::time::Instant;

#[test]
fn the_work_runs_on_the_contexts_threads() {
    for threads in [1, 2, 3] {
        let ctx = Context::new(threads).unwrap();
        assert_eq!(ctx.threads(), threads);
        let seen = ctx
            .run("test", &mut |_, _| true, || -> Result<usize> {
                // Inside the work, rayon's current pool is the context's.
                Ok(rayon::current_num_threads())
            })
            .unwrap();
        assert_eq!(seen, threads);
    }
}

#[test]
fn progress_is_monotone_named_and_reaches_one() {
    let ctx = Context::new(2).unwrap();
    let mut reports = Vec::new();
    let out = ctx
        .run(
            "test",
            &mut |f, stage| {
                reports.push((f, stage.to_string()));
                true
            },
            || -> Result<u64> {
                stage("first", 0.0, 0.5, || {
                    let counter = Counter::new(100);
                    (0..100).into_par_iter().for_each(|_| {
                        std::thread::sleep(Duration::from_millis(3));
                        counter.add(1);
                    });
                });
                stage("second", 0.5, 1.0, || {
                    for i in 0..10 {
                        std::thread::sleep(Duration::from_millis(15));
                        report(i as f64 / 10.0);
                    }
                });
                Ok(7)
            },
        )
        .unwrap();
    assert_eq!(out, 7);
    assert_eq!(reports.first().unwrap().0, 0.0);
    assert_eq!(reports.last().unwrap().0, 1.0);
    assert!(reports.windows(2).all(|w| w[0].0 <= w[1].0), "{reports:?}");
    assert!(reports.len() >= 5, "a report every 40 ms: {reports:?}");
    assert!(reports.iter().any(|r| r.1 == "first"), "{reports:?}");
    assert!(reports.iter().any(|r| r.1 == "second"), "{reports:?}");
    let in_second = reports.iter().filter(|r| r.1 == "second");
    assert!(in_second.clone().all(|r| r.0 >= 0.5), "{reports:?}");
}

#[test]
fn a_false_return_cancels_at_the_next_checkpoint_and_the_context_stays_usable() {
    let ctx = Context::new(2).unwrap();
    let mut calls = 0;
    let mut asked = None;
    let started = Instant::now();
    let out: Result<()> = ctx.run(
        "test",
        &mut |_, _| {
            calls += 1;
            if calls == 3 {
                asked = Some(Instant::now());
                return false;
            }
            true
        },
        || loop {
            std::thread::sleep(Duration::from_millis(5));
            check()?;
            if started.elapsed() > Duration::from_secs(10) {
                return Ok(());
            }
        },
    );
    assert!(matches!(out, Err(Error::Cancelled)), "{out:?}");
    let latency = asked.unwrap().elapsed();
    assert!(latency < Duration::from_millis(200), "{latency:?}");
    // Cancelling at the very first report never starts the work.
    let mut ran = false;
    let out: Result<()> = ctx.run("test", &mut |_, _| false, || {
        ran = true;
        Ok(())
    });
    assert!(matches!(out, Err(Error::Cancelled)) && !ran);
    assert_eq!(
        ctx.run("test", &mut |_, _| true, || Ok::<_, Error>(5))
            .unwrap(),
        5
    );
}

#[test]
fn outside_a_context_checkpoints_do_nothing() {
    assert!(!cancelled());
    assert!(check().is_ok());
    assert!(reserve(u64::MAX, "anything").is_ok());
    assert!(Counter::new(3).add(1));
    assert_eq!(stage("x", 0.0, 1.0, || 4), 4);
}

#[test]
fn the_memory_budget_refuses_before_allocating() {
    let ctx = Context::with_memory_budget(1, 1000).unwrap();
    assert_eq!(ctx.memory_budget(), 1000);
    let e = ctx
        .run("test", &mut |_, _| true, || reserve(1001, "a test array"))
        .unwrap_err();
    let text = e.to_string();
    assert!(matches!(e, Error::TooLarge(_)), "{text}");
    assert!(text.contains("1001") && text.contains("1000"), "{text}");
    assert!(ctx
        .run("test", &mut |_, _| true, || reserve(1000, "fits"))
        .is_ok());
}

#[test]
fn a_call_on_a_busy_context_is_refused_and_a_panic_is_resumed() {
    let ctx = Context::new(1).unwrap();
    let out: Result<()> = ctx.run("test", &mut |_, _| true, || {
        ctx.run("test", &mut |_, _| true, || Ok::<_, Error>(()))
    });
    assert!(matches!(out, Err(Error::InvalidArgument(_))), "{out:?}");
    let panicked = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let _: Result<()> = ctx.run("test", &mut |_, _| true, || panic!("boom"));
    }));
    assert!(panicked.is_err());
    assert_eq!(
        ctx.run("test", &mut |_, _| true, || Ok::<_, Error>(1))
            .unwrap(),
        1
    );
}
