//! Phase timing of long computations (the eigensolvers), compiled in only with the
//! `timing` feature, which the command line enables. Without it every call is a no-op, no clock
//! is read inside the numerics, and the phase lists are empty.

/// Seconds per named phase, each measured from the previous [`lap`](Self::lap) (or the start).
#[derive(Debug, Default)]
pub struct PhaseClock {
    #[cfg(feature = "timing")]
    last: Option<std::time::Instant>,
    phases: Vec<(&'static str, f64)>,
}

impl PhaseClock {
    /// A clock started now.
    pub fn start() -> PhaseClock {
        PhaseClock {
            #[cfg(feature = "timing")]
            last: Some(std::time::Instant::now()),
            phases: Vec::new(),
        }
    }

    /// Records the phase `name` as the time since the previous lap, and restarts.
    pub fn lap(&mut self, name: &'static str) {
        #[cfg(feature = "timing")]
        {
            let now = std::time::Instant::now();
            let seconds = self.last.map_or(0.0, |t| (now - t).as_secs_f64());
            self.phases.push((name, seconds));
            self.last = Some(now);
        }
        #[cfg(not(feature = "timing"))]
        let _ = name;
    }

    /// Adds the time since the previous lap to the phase `name` (created at its first lap),
    /// and restarts: phases that recur in a loop are summed.
    pub fn accumulate(&mut self, name: &'static str) {
        #[cfg(feature = "timing")]
        {
            let now = std::time::Instant::now();
            let seconds = self.last.map_or(0.0, |t| (now - t).as_secs_f64());
            match self.phases.iter_mut().find(|p| p.0 == name) {
                Some(p) => p.1 += seconds,
                None => self.phases.push((name, seconds)),
            }
            self.last = Some(now);
        }
        #[cfg(not(feature = "timing"))]
        let _ = name;
    }

    /// Appends phases measured elsewhere (they keep their own times), and restarts.
    pub fn extend(&mut self, phases: &[(&'static str, f64)]) {
        self.phases.extend_from_slice(phases);
        #[cfg(feature = "timing")]
        {
            self.last = Some(std::time::Instant::now());
        }
    }

    /// The phases recorded (empty without the `timing` feature).
    pub fn into_phases(self) -> Vec<(&'static str, f64)> {
        self.phases
    }
}
