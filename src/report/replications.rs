//! The report of `torpl run --replications R` (issue 15): each statistic of
//! the line's report as its mean over R independent replications, with the
//! sample standard deviation and the 95 % confidence interval of the mean
//! (Student's t with R − 1 degrees of freedom), as a human table and as JSON.

use crate::line::Report;
use serde::Serialize;
use std::fmt::Write;

/// Fewer deliveries than this after the warm-up, in some replication, and
/// the report warns that its intervals mean little.
pub const MIN_STEADY_DELIVERIES: u64 = 30;

/// t_{0.975, ν} for ν = 1..=30 degrees of freedom.
const T975: [f64; 30] = [
    12.706205, 4.302653, 3.182446, 2.776445, 2.570582, 2.446912, 2.364624, 2.306004, 2.262157,
    2.228139, 2.200985, 2.178813, 2.160369, 2.144787, 2.131450, 2.119905, 2.109816, 2.100922,
    2.093024, 2.085963, 2.079614, 2.073873, 2.068658, 2.063899, 2.059539, 2.055529, 2.051831,
    2.048407, 2.045230, 2.042272,
];

/// The 0.975 quantile of Student's t with `df` degrees of freedom: the table
/// up to 30, then the Cornish-Fisher expansion about the normal quantile
/// (error below 1e-5 there).
pub fn t975(df: usize) -> f64 {
    if df == 0 {
        return f64::INFINITY;
    }
    if df <= T975.len() {
        return T975[df - 1];
    }
    let z: f64 = 1.959_963_984_540_054;
    let v = df as f64;
    let (z3, z5, z7) = (z.powi(3), z.powi(5), z.powi(7));
    z + (z3 + z) / (4.0 * v)
        + (5.0 * z5 + 16.0 * z3 + 3.0 * z) / (96.0 * v * v)
        + (3.0 * z7 + 19.0 * z5 + 17.0 * z3 - 15.0 * z) / (384.0 * v * v * v)
}

/// A statistic over replications.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Stat {
    pub mean: f64,
    /// The sample standard deviation (n − 1); 0 for one replication.
    pub sd: f64,
    /// mean ∓ t_{0.975, n−1} sd / √n; for one replication, [mean, mean].
    pub ci95: [f64; 2],
}

impl Stat {
    /// Of the values, in replication order; `None` for none.
    pub fn of(xs: &[f64]) -> Option<Stat> {
        let n = xs.len();
        if n == 0 {
            return None;
        }
        let mean = xs.iter().sum::<f64>() / n as f64;
        if n == 1 {
            return Some(Stat {
                mean,
                sd: 0.0,
                ci95: [mean, mean],
            });
        }
        let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1) as f64;
        let sd = var.sqrt();
        let half = t975(n - 1) * sd / (n as f64).sqrt();
        Some(Stat {
            mean,
            sd,
            ci95: [mean - half, mean + half],
        })
    }
}

/// One device's share of the steady state WORKING, over replications.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DeviceStat {
    pub name: String,
    pub working: Option<Stat>,
    /// A machine that breaks down: its availability and its failure count
    /// over the steady state.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub availability: Option<Stat>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failures: Option<Stat>,
}

/// The statistics of R replications.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Replicated {
    pub program: String,
    pub cell: String,
    pub replications: usize,
    pub seed: u64,
    /// The cycle-time window starts after this delivery (`--warmup-parts`,
    /// else half the parts); `None` for a `--horizon` run without it.
    pub warmup_parts: Option<u64>,
    pub cycle_time: Option<Stat>,
    pub throughput_per_hour: Option<Stat>,
    /// The mean flow time of the parts delivered after the warm-up.
    pub flow_time: Option<Stat>,
    /// The robot's share of the steady state (after the warm-up) not idle.
    pub robot_busy: Option<Stat>,
    /// Each machine's share of the steady state WORKING, and its
    /// availability over it.
    pub devices: Vec<DeviceStat>,
    /// The fewest deliveries after the warm-up in one replication.
    pub min_steady_deliveries: u64,
}

impl Replicated {
    /// Of the replications' reports, in replication order; `devices` names
    /// the devices (the feeder first).
    pub fn of(
        program: String,
        cell: String,
        seed: u64,
        warmup_parts: Option<u64>,
        devices: &[String],
        reports: &[Report],
    ) -> Replicated {
        let stat = |f: &dyn Fn(&Report) -> Option<f64>| {
            let xs: Vec<f64> = reports.iter().filter_map(f).collect();
            // A statistic some replication lacks has no mean over all.
            if xs.len() == reports.len() {
                Stat::of(&xs)
            } else {
                None
            }
        };
        let machines = devices.len().saturating_sub(2);
        Replicated {
            program,
            cell,
            replications: reports.len(),
            seed,
            warmup_parts,
            cycle_time: stat(&|r| r.cycle_time),
            throughput_per_hour: stat(&|r| r.throughput_per_hour),
            flow_time: stat(&|r| r.flow_time.and_then(|f| f.steady_mean)),
            robot_busy: stat(&|r| r.steady.as_ref().map(|s| s.robot_busy)),
            devices: (1..=machines)
                .map(|j| DeviceStat {
                    name: devices[j].clone(),
                    working: stat(&|r| r.steady.as_ref()?.working.get(j).copied()),
                    availability: stat(&|r| *r.steady.as_ref()?.availability.get(j)?),
                    failures: stat(&|r| r.steady.as_ref()?.failures.get(j)?.map(|f| f as f64)),
                })
                .collect(),
            min_steady_deliveries: reports
                .iter()
                .map(|r| r.steady_deliveries)
                .min()
                .unwrap_or(0),
        }
    }

    /// True when some replication delivered fewer than
    /// [`MIN_STEADY_DELIVERIES`] parts after the warm-up.
    pub fn too_short(&self) -> bool {
        self.min_steady_deliveries < MIN_STEADY_DELIVERIES
    }

    /// The table a person reads.
    pub fn human(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "program: {}   cell: {}   replications: {}   seed: {}",
            self.program, self.cell, self.replications, self.seed
        );
        match self.warmup_parts {
            Some(w) => {
                let _ = writeln!(s, "steady state after delivery {w} of each replication");
            }
            None => {
                let _ = writeln!(s, "steady state over the second half of each replication");
            }
        }
        let _ = writeln!(
            s,
            "{:<22} {:>12} {:>27} {:>10}",
            "statistic", "mean", "95% confidence interval", "sd"
        );
        let mut row = |name: &str, st: &Option<Stat>, unit: &str| {
            let _ = match st {
                Some(st) => writeln!(
                    s,
                    "{:<22} {:>12} {:>27} {:>10}",
                    name,
                    format!("{:.3}{unit}", st.mean),
                    format!("[{:.3}, {:.3}]", st.ci95[0], st.ci95[1]),
                    format!("{:.3}", st.sd)
                ),
                None => writeln!(s, "{name:<22} {:>12}", "-"),
            };
        };
        row("cycle_time (s)", &self.cycle_time, "");
        row("throughput (/h)", &self.throughput_per_hour, "");
        row("flow_time (s)", &self.flow_time, "");
        row("robot busy (share)", &self.robot_busy, "");
        for d in &self.devices {
            row(&format!("{} working (share)", d.name), &d.working, "");
            if d.availability.is_some() {
                row(&format!("{} availability", d.name), &d.availability, "");
                row(&format!("{} failures", d.name), &d.failures, "");
            }
        }
        if self.too_short() {
            let _ = writeln!(
                s,
                "warning: a replication delivered only {} parts after the warm-up (fewer than {}): \
                 the intervals mean little; run more --details",
                self.min_steady_deliveries, MIN_STEADY_DELIVERIES
            );
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t_quantiles_match_the_tables() {
        assert_eq!(t975(1), 12.706205);
        assert!((t975(49) - 2.009575).abs() < 1e-5, "{}", t975(49));
        assert!((t975(99) - 1.984217).abs() < 1e-5, "{}", t975(99));
        assert!((t975(1_000_000) - 1.959966).abs() < 1e-5);
    }

    #[test]
    fn a_stat_is_mean_sd_and_t_interval() {
        let st = Stat::of(&[1.0, 2.0, 3.0, 4.0]).expect("four values");
        assert_eq!(st.mean, 2.5);
        let sd = (5.0f64 / 3.0).sqrt();
        assert!((st.sd - sd).abs() < 1e-12);
        let half = 3.182446 * sd / 2.0;
        assert!((st.ci95[0] - (2.5 - half)).abs() < 1e-12);
        assert!((st.ci95[1] - (2.5 + half)).abs() < 1e-12);
        assert_eq!(Stat::of(&[]), None);
        assert_eq!(Stat::of(&[7.0]).map(|s| s.ci95), Some([7.0, 7.0]));
    }
}
