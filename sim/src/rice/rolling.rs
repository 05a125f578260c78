//! Rolling resistance as a contact law: the constant directional torque
//! model (CDT, model A of Ai, Chen, Rotter and Ooi, "Assessment of rolling
//! resistance models in discrete element simulations", Powder Technology
//! 206 (2011) 269-282). rapier 0.36 has none.
//!
//! Per touching contact of a grain (with a grain, a wall or the spoon):
//!   M_r = -mu_r R_r |F_n| w_rel / |w_rel|
//! with `w_rel` the relative angular velocity without its twist part (the
//! component along the contact normal), `R_r` the rolling radius
//! (r_i r_j / (r_i + r_j): r/2 between two grains, r against a wall) and
//! `F_n` the normal force. With an impulse solver the law is applied after
//! each step as an angular impulse `mu_r R_r J_n` (J_n: that step's normal
//! impulse of the pair, which rapier keeps), capped so that it at most
//! stops the relative rolling of the pair (counting the inertia of rolling
//! about the contact point, see [`RollingLaw::apply`]) and never reverses it. Contacts
//! are visited in the narrow phase's (deterministic) order and each sees the
//! angular velocities the previous ones left.

use rapier3d::prelude::*;

use super::config::FoodConfig;
use super::particles::{untag, TAG_PARTICLE};

/// Inertia of a solid sphere rolling about its contact point, in units of
/// its inertia about its centre: (2/5 + 1) / (2/5).
const ROLLING_INERTIA: f32 = 3.5;

/// The law for one food (every grain the same sphere).
#[derive(Debug, Clone, Copy)]
pub struct RollingLaw {
    /// Rolling coefficient mu_r (dimensionless).
    pub coefficient: f32,
    radius: f32,
    /// 1 / (2/5 m r^2) of a grain (1/(kg m^2)).
    inv_inertia: f32,
}

impl RollingLaw {
    /// The law of a food, `None` when it has no rolling friction.
    pub fn of(food: &FoodConfig) -> Option<Self> {
        let mu = food.rolling_friction.filter(|m| *m > 0.0)?;
        let r = food.radius;
        let m = 4.0 / 3.0 * std::f64::consts::PI * r.powi(3) * food.density;
        Some(RollingLaw {
            coefficient: mu as f32,
            radius: r as f32,
            inv_inertia: (1.0 / (0.4 * m * r * r)) as f32,
        })
    }

    /// Applies the rolling torques of the last step's contacts to the
    /// grains' angular velocities. Returns the number of contacts that
    /// acted.
    pub fn apply(&self, w: &mut PhysicsWorld) -> usize {
        let PhysicsWorld {
            narrow_phase,
            colliders,
            bodies,
            ..
        } = w;
        let mut acted = 0;
        for pair in narrow_phase.contact_pairs() {
            let jn = pair.total_impulse_magnitude();
            if jn <= 0.0 {
                continue;
            }
            let (Some(c1), Some(c2)) =
                (colliders.get(pair.collider1), colliders.get(pair.collider2))
            else {
                continue;
            };
            let g1 = untag(c1.user_data).0 == TAG_PARTICLE;
            let g2 = untag(c2.user_data).0 == TAG_PARTICLE;
            if !g1 && !g2 {
                continue;
            }
            // a side that the law turns: a dynamic, awake grain
            let turned = |g: bool, c: &Collider| {
                c.parent()
                    .filter(|h| g && bodies[*h].is_dynamic() && !bodies[*h].is_sleeping())
            };
            let (d1, d2) = (turned(g1, c1), turned(g2, c2));
            if d1.is_none() && d2.is_none() {
                continue;
            }
            let angvel = |c: &Collider| c.parent().map_or(Vector::ZERO, |h| bodies[h].angvel());
            let (w1, w2) = (angvel(c1), angvel(c2));
            let n = pair.total_impulse().normalize_or_zero();
            if n == Vector::ZERO {
                continue;
            }
            let rel = w1 - w2;
            let rolling = rel - n * rel.dot(n);
            let speed = rolling.length();
            if speed.is_nan() || speed <= 0.0 {
                continue;
            }
            let dir = rolling / speed;
            let r_roll = if g1 && g2 {
                0.5 * self.radius
            } else {
                self.radius
            };
            // The cap: a grain that rolls without slipping turns about its
            // contact point, with the inertia I + m r^2 = 3.5 I; the solver's
            // friction shares an angular impulse on the centre between spin
            // and travel in the next step. Capping with I alone would let it
            // remove only 1/3.5 of the rolling per step, and a grain on a
            // flank would creep for ever; the cap here at most stops the
            // rolling mode and never reverses it.
            let sides = (d1.is_some() as u8 + d2.is_some() as u8) as f32;
            let k = sides * self.inv_inertia / ROLLING_INERTIA;
            let impulse = (self.coefficient * r_roll * jn).min(speed / k);
            let dw = dir * (impulse * self.inv_inertia);
            if let Some(h) = d1 {
                bodies[h].set_angvel(w1 - dw, false);
            }
            if let Some(h) = d2 {
                bodies[h].set_angvel(w2 + dw, false);
            }
            acted += 1;
        }
        acted
    }
}

/// One physics step followed by the rolling law (if any).
pub(crate) fn step(w: &mut PhysicsWorld, law: Option<&RollingLaw>) {
    w.step();
    if let Some(l) = law {
        l.apply(w);
    }
}
