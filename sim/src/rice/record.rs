//! What a rollout reports: sampled spoon poses and region masses over time,
//! final masses after settling, contacts, joint-limit flags, losses,
//! validity, timings. Serializable (serde) for the CLI and the oracle.

use serde::Serialize;

use nalgebra::Point3;

use super::geometry::Bowl;
use super::regions::{LossKind, Region};

/// Masses (g) per region at one instant.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct RegionMasses {
    /// In the spoon (g).
    pub spoon_g: f64,
    /// In the target bowl (g).
    pub target_g: f64,
    /// In the source container (g).
    pub source_g: f64,
    /// Spilled on the table (g).
    pub table_g: f64,
    /// Spilled on the floor (g).
    pub floor_g: f64,
    /// In the air (g).
    pub air_g: f64,
    /// Lost (through geometry or out of the world) (g).
    pub lost_g: f64,
}

impl RegionMasses {
    /// From per-region grain counts (indexed by [`Region::index`]) and the
    /// mass of one grain (g).
    pub fn from_counts(counts: &[usize; 7], grain_g: f64) -> Self {
        let m = |r: Region| counts[r.index()] as f64 * grain_g;
        RegionMasses {
            spoon_g: m(Region::Spoon),
            target_g: m(Region::Target),
            source_g: m(Region::Source),
            table_g: m(Region::Table),
            floor_g: m(Region::Floor),
            air_g: m(Region::Air),
            lost_g: m(Region::Lost),
        }
    }

    /// Spilled = table + floor + air (g).
    pub fn spilled_g(&self) -> f64 {
        self.table_g + self.floor_g + self.air_g
    }

    /// Sum of all regions (g): equals the total mass (mass conservation).
    pub fn sum_g(&self) -> f64 {
        self.spoon_g + self.target_g + self.source_g + self.spilled_g() + self.lost_g
    }
}

/// Time series sampled at the record rate.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Samples {
    /// Sample times (s), from the trajectory's start.
    pub t: Vec<f64>,
    /// Spoon mount position (m).
    pub spoon_pos: Vec<[f64; 3]>,
    /// Spoon mount orientation, quaternion [x, y, z, w].
    pub spoon_quat: Vec<[f64; 4]>,
    /// Spoon bowl centre position (m).
    pub bowl_pos: Vec<[f64; 3]>,
    /// Region masses (g).
    pub masses: Vec<RegionMasses>,
    /// Scale reading under the target bowl (g): contact force from the
    /// grains divided by g.
    pub scale_target_g: Vec<f64>,
    /// Grains simulated as dynamic bodies (the rest are frozen).
    pub dynamic_grains: Vec<usize>,
    /// Dynamic grains awake.
    pub awake_grains: Vec<usize>,
    /// Wall time since the rollout started (s), for per-phase speeds (the
    /// only non-deterministic column).
    pub wall_s: Vec<f64>,
}

/// Where a grain was when it left the spoon.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Over {
    /// Over the target bowl's rim.
    Target,
    /// Over the source container's rim.
    Source,
    /// Anywhere else.
    Elsewhere,
}

/// A grain leaving the spoon.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Departure {
    /// Time (s).
    pub t: f64,
    /// Grain index.
    pub particle: usize,
    /// What the grain was over when it left.
    pub over: Over,
    /// Position when it left (m).
    pub pos: [f64; 3],
    /// Region at the end of the rollout.
    pub final_region: Region,
}

/// Contacts between a robot part (a link or the spoon) and a static part or
/// another robot link, accumulated over the rollout.
#[derive(Debug, Clone, Serialize)]
pub struct ContactReport {
    /// Robot link name, or `spoon`.
    pub robot_part: String,
    /// `table`, `source`, `target`, `floor`, or another link's name.
    pub other: String,
    /// Physics steps with a penetrating contact.
    pub steps: usize,
    /// Separate contact episodes (touch, release, touch again counts 2).
    pub episodes: usize,
    /// First time of contact (s).
    pub first_time_s: f64,
    /// Last time of contact (s).
    pub last_time_s: f64,
    /// Deepest penetration (m).
    pub max_penetration_m: f64,
}

/// A joint value outside its URDF limits (flagged, never clamped): one
/// excursion from leaving the range to coming back.
#[derive(Debug, Clone, Serialize)]
pub struct JointLimitFlag {
    /// Joint name.
    pub joint: String,
    /// When the value left the range (s).
    pub t_start: f64,
    /// When it came back (s) (the end of the trajectory if it did not).
    pub t_end: f64,
    /// Time of the worst value (s).
    pub t_worst: f64,
    /// Worst value (rad).
    pub value: f64,
    /// The limit it passed (rad).
    pub limit: f64,
    /// `lower` or `upper`.
    pub side: &'static str,
}

/// A lost grain.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct LostParticle {
    /// Grain index.
    pub particle: usize,
    /// When it was lost (s).
    pub t: f64,
    /// Why.
    pub kind: LossKind,
    /// Where (m) (non-finite values as NaN become null in JSON).
    pub pos: [f64; 3],
}

/// Final state after the settling phase.
#[derive(Debug, Clone, Serialize)]
pub struct FinalState {
    /// Region masses (g).
    pub masses: RegionMasses,
    /// Grains per region, in [`Region::ALL`] order.
    pub counts: [usize; 7],
    /// Scale reading under the target bowl (g).
    pub scale_target_g: f64,
    /// Whether every grain came to rest (slower than the settle speed)
    /// before the settle cap.
    pub settled: bool,
    /// Settling time used after the trajectory (s).
    pub settle_time_s: f64,
    /// Speed of the fastest grain at the end (m/s).
    pub max_speed: f64,
}

/// Wall time per phase of the rollout (s) and steps.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Timings {
    /// Restoring the settled state (s); with a pile seed, also pouring that
    /// pile on its first use in the process, or perturbing pile 0.
    pub restore_s: f64,
    /// Playing the trajectory (s).
    pub trajectory_s: f64,
    /// Final settling (s).
    pub settle_s: f64,
    /// Physics steps during the trajectory.
    pub trajectory_steps: usize,
    /// Physics steps while settling.
    pub settle_steps: usize,
    /// Inside rapier's `step` (s).
    pub physics_s: f64,
    /// Our bookkeeping per step (classification, contacts, freezing) (s).
    pub bookkeeping_s: f64,
}

/// The full record of one rollout.
#[derive(Debug, Clone, Serialize)]
pub struct RolloutRecord {
    /// Attempt label (used for rerun entity paths).
    pub attempt: String,
    /// Seed of the settled pile.
    pub pile_seed: u64,
    /// The perturbation of pile `pile_seed` this rollout started from
    /// (`settle.seeds = "perturb"`; None: the pile as settled or poured).
    pub perturb_seed: Option<u64>,
    /// Grains.
    pub particles: usize,
    /// Mass of one grain (g).
    pub grain_mass_g: f64,
    /// Total grain mass (g).
    pub total_mass_g: f64,
    /// Physics rate (Hz).
    pub rate_hz: f64,
    /// Trajectory duration (s).
    pub trajectory_time_s: f64,
    /// Simulated time, trajectory plus settling (s).
    pub sim_time_s: f64,
    /// Wall time of the whole rollout (s).
    pub wall_time_s: f64,
    /// Per-phase wall times.
    pub timings: Timings,
    /// Time series.
    pub samples: Samples,
    /// Final state.
    pub final_state: FinalState,
    /// Every time a grain left the spoon.
    pub departures: Vec<Departure>,
    /// Robot/spoon contacts with the table, bowls and floor.
    pub contacts: Vec<ContactReport>,
    /// Robot self-contacts (pairs not touching at the start).
    pub self_contacts: Vec<ContactReport>,
    /// Joint values outside the URDF limits.
    pub joint_limit_flags: Vec<JointLimitFlag>,
    /// Lost grains.
    pub lost: Vec<LostParticle>,
    /// Count of lost grains.
    pub lost_particles: usize,
    /// Whether the rollout is a result (no blow-up).
    pub valid: bool,
    /// Why not, if not.
    pub invalid_reason: Option<String>,
    /// Final grain positions (m), f32 as simulated: for determinism checks.
    #[serde(skip)]
    pub final_positions: Vec<[f32; 3]>,
}

/// The few numbers the CLI prints and the oracle judges by.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct RolloutSummary {
    /// Mass in the target bowl after settling (g).
    pub target_mass_g: f64,
    /// Mass left in the spoon (g).
    pub spoon_mass_g: f64,
    /// Mass in the source container (g).
    pub source_mass_g: f64,
    /// Spilled mass: table, floor, air (g).
    pub spilled_mass_g: f64,
    /// Lost mass (g).
    pub lost_mass_g: f64,
    /// Total grain mass (g).
    pub total_mass_g: f64,
    /// Scale reading under the target bowl (g).
    pub scale_target_g: f64,
    /// Lost grains.
    pub lost_particles: usize,
    /// Simulated time (s).
    pub sim_time_s: f64,
    /// Wall time (s).
    pub wall_time_s: f64,
    /// Whether the grains came to rest before the settle cap.
    pub settled: bool,
    /// Whether the rollout is a result.
    pub valid: bool,
    /// Why not, if not.
    pub invalid_reason: Option<String>,
    /// Joint-limit excursions.
    pub joint_limit_flags: usize,
}

impl RolloutRecord {
    /// The summary.
    pub fn summary(&self) -> RolloutSummary {
        let m = &self.final_state.masses;
        RolloutSummary {
            target_mass_g: m.target_g,
            spoon_mass_g: m.spoon_g,
            source_mass_g: m.source_g,
            spilled_mass_g: m.spilled_g(),
            lost_mass_g: m.lost_g,
            total_mass_g: self.total_mass_g,
            scale_target_g: self.final_state.scale_target_g,
            lost_particles: self.lost_particles,
            sim_time_s: self.sim_time_s,
            wall_time_s: self.wall_time_s,
            settled: self.final_state.settled,
            valid: self.valid,
            invalid_reason: self.invalid_reason.clone(),
            joint_limit_flags: self.joint_limit_flags.len(),
        }
    }

    /// Times (s) at which grains left the spoon while not over the target
    /// bowl, sorted; includes grains falling back into the source while
    /// scooping (see [`RolloutRecord::spill_times`] for the ones that ended
    /// outside both bowls).
    pub fn left_spoon_not_over_target_times(&self) -> Vec<f64> {
        let mut v: Vec<f64> = self
            .departures
            .iter()
            .filter(|d| d.over != Over::Target)
            .map(|d| d.t)
            .collect();
        v.sort_by(f64::total_cmp);
        v
    }

    /// Times (s) at which grains left the spoon that ended spilled or lost
    /// (not in the target bowl, not back in the source), sorted: the
    /// temporal feedback of a failed attempt.
    pub fn spill_times(&self) -> Vec<f64> {
        let mut v: Vec<f64> = self
            .departures
            .iter()
            .filter(|d| {
                d.over != Over::Target
                    && (d.final_region.is_spilled() || d.final_region == Region::Lost)
            })
            .map(|d| d.t)
            .collect();
        v.sort_by(f64::total_cmp);
        v
    }

    /// Mass (g) in the spoon when the scoop ends: at the first sample after
    /// the last one with the spoon's bowl centre inside `source`'s inner
    /// volume (up to its rim), i.e. what the spoon carries away from the
    /// container before any of the carry or the pour. 0 if the bowl never
    /// entered the container; the spoon's mass at the last sample if it never
    /// left. What a teacher who watches only the scoop would judge.
    pub fn scooped_mass_g(&self, source: &Bowl) -> f64 {
        let s = &self.samples;
        let inside = |p: &[f64; 3]| source.contains(&Point3::new(p[0], p[1], p[2]), 0.0);
        match s.bowl_pos.iter().rposition(inside) {
            None => 0.0,
            Some(i) => s
                .masses
                .get(i + 1)
                .or(s.masses.last())
                .map_or(0.0, |m| m.spoon_g),
        }
    }

    /// Mass (g) whose last departure from the spoon happened over the target.
    pub fn delivered_over_target_g(&self) -> f64 {
        let mut last: std::collections::BTreeMap<usize, Over> = Default::default();
        for d in &self.departures {
            last.insert(d.particle, d.over);
        }
        last.values().filter(|o| **o == Over::Target).count() as f64 * self.grain_mass_g
    }
}
