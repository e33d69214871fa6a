//! Rigid bodies (Capasso et al. 2023, Eqs. 9-12): the fluid's force and moment on each body,
//! summed over its particles from the pair loop's body blocks, and Newton-Euler for its centre
//! of gravity and attitude with the case's mass, CG and principal inertias, integrated inside the
//! Symplectic step as the fluid is:
//!
//!   before the predictor (loads at t):        c' = c + dt/2 v,   v' = v + dt/2 a,
//!                                             q' = exp(dt/2 w) q, w' = w + dt/2 alpha
//!   before the corrector (loads at t + dt/2): v+ = v + dt a',    c+ = c + dt (v + v+) / 2,
//!                                             w+ = w + dt alpha', q+ = exp(dt (w + w+) / 2) q
//!
//! with a = (F + m g) / m and alpha = I^-1 (M - w x I w), I = R I_body R^T in the world frame,
//! and every body particle then placed rigidly, r = c + R r_body, v = v_c + w x (r - c). The
//! attitude is a unit quaternion (no drift of the rotation over long runs). The held degrees of
//! freedom (the case's `dof` lists the free ones) are held in the world frame: their components
//! of a, v, alpha and w stay zero. In 2D the mass and inertia are per metre of width, as the
//! fluid's loads are. With `symmetry_y0` only the y >= 0 half's particles exist: the loads are
//! doubled (docs/cases.md); the symmetry forbids sway, roll and yaw, whose loads cancel.
//!
//! A body may be held where it starts until its `release` time, so that it is let go into water
//! that has settled around it; its loads are written meanwhile.
//!
//! A body may also carry a constant external force (`force`), and a body with a prescribed
//! motion (`motion`, a CSV of CG position and Euler angles against time) follows it instead of
//! its loads: at t + dt/2 in the predictor, at t + dt in the corrector, with the velocity and
//! the Euler-angle rates (the angular velocity, exact for a rotation about one axis) of the
//! interpolated series; its loads are still summed and written (forced-oscillation tests).
//!
//! Each body particle's normal and surface point turn and move with it (mDBC mirrors the fluid
//! across them, mdbc.rs).

use super::surface_pressure::SurfacePressure;
use super::{Effect, EffectState, Table};
use crate::hooks::{BodyLoad, Changes, StepView};
use crate::solver::Solver;
use anyhow::{Context, Result};
use flume_schema::Case;
use flume_schema::body::{BodySample, COLUMNS, PrescribedMotion};
use flume_schema::case::Dof;
use flume_schema::particles::NO_BODY;
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

/// A body's state: centre of gravity, its velocity, attitude and angular velocity (world frame).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Motion {
    c: Vector3<f64>,
    v: Vector3<f64>,
    q: UnitQuaternion<f64>,
    w: Vector3<f64>,
}

struct Body {
    name: String,
    mass: f64,
    /// Principal moments about the CG, in the body frame.
    inertia: Matrix3<f64>,
    /// 1 for a free component, 0 for a held one (x, y, z).
    free_lin: Vector3<f64>,
    free_ang: Vector3<f64>,
    /// Constant external force [N].
    force: Vector3<f64>,
    /// Held until this time [s] (the case's `release`).
    release: f64,
    prescribed: Option<PrescribedMotion>,
    now: Motion,
    /// At the start of the step.
    start: Motion,
    /// The fluid's load at the last force evaluation (about the CG), for the output.
    load: BodyLoad,
    rows: Vec<Vec<f64>>,
}

pub struct RigidBodies {
    bodies: Vec<Body>,
    /// The columns of every body_<name>.csv.
    header: Vec<String>,
    /// Body-frame position, surface point and normal of each body particle, by particle id
    /// (slot into `local`).
    slot: Vec<u32>,
    local: Vec<Local>,
    gravity: Vector3<f64>,
    /// The y = 0 symmetry plane: the case holds the y >= 0 half of each body, whose loads count
    /// twice.
    symmetric: bool,
    interval: f64,
    next: f64,
    loads: Vec<BodyLoad>,
    centres: Vec<[f64; 3]>,
    /// Each body's linear and angular acceleration at the last evaluation (kept: no allocation
    /// in the step).
    acc: Vec<(Vector3<f64>, Vector3<f64>)>,
    /// The bodies' pressure loads integrated over their meshes (`loads = "surface"`), added to
    /// the pair loop's viscous part; None where the pair loop sums both.
    surface: Option<SurfacePressure>,
}

/// A body particle in its body's frame (about the CG).
#[derive(Debug, Clone, Copy)]
struct Local {
    position: Vector3<f64>,
    surface: Vector3<f64>,
    normal: Vector3<f64>,
}

/// The attitude of Euler angles [roll, pitch, yaw], R = Rz(yaw) Ry(pitch) Rx(roll), as the case
/// and gencase place the mesh (flume_schema::mesh::rotation_matrix).
fn attitude(rot: [f64; 3]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_euler_angles(rot[0], rot[1], rot[2])
}

impl RigidBodies {
    /// The case's bodies, their particles found in `solver`'s state (role body, body index);
    /// reads the prescribed motions.
    pub fn new(case: &Case, solver: &Solver) -> Result<RigidBodies> {
        let s = &solver.state;
        let mut slot = vec![u32::MAX; s.next_id as usize];
        let mut local = Vec::new();
        let bodies: Vec<Body> = case
            .body
            .iter()
            .enumerate()
            .map(|(k, b)| -> Result<Body> {
                let prescribed = case
                    .body_motion(k)
                    .map(|p| {
                        PrescribedMotion::read(&p).with_context(|| {
                            format!("reading body {:?}'s prescribed motion", b.name)
                        })
                    })
                    .transpose()?;
                let free = |d: Dof| if b.dof.contains(&d) { 1.0 } else { 0.0 };
                let free_lin = Vector3::new(free(Dof::Surge), free(Dof::Sway), free(Dof::Heave));
                let free_ang = Vector3::new(free(Dof::Roll), free(Dof::Pitch), free(Dof::Yaw));
                let now = Motion {
                    c: Vector3::from(b.position),
                    v: Vector3::from(b.velocity).component_mul(&free_lin),
                    q: attitude(b.rotation),
                    w: Vector3::from(b.angular_velocity).component_mul(&free_ang),
                };
                Ok(Body {
                    name: b.name.clone(),
                    mass: b.mass,
                    inertia: Matrix3::from_diagonal(&Vector3::from(b.inertia)),
                    free_lin,
                    free_ang,
                    force: Vector3::from(b.force),
                    release: b.release,
                    prescribed,
                    now,
                    start: now,
                    load: BodyLoad::default(),
                    rows: Vec::new(),
                })
            })
            .collect::<Result<_>>()?;
        for i in 0..s.len() {
            let k = s.body[i] as usize;
            if s.body[i] == NO_BODY || k >= bodies.len() || !s.role[i].is_solid() {
                continue;
            }
            let m = &bodies[k].now;
            let r = Vector3::new(s.x[i], s.y[i], s.z[i]) - m.c;
            let sp = Vector3::from(s.surface[i]) - m.c;
            let n = Vector3::from(s.normal[i].map(|c| c as f64));
            slot[s.id[i] as usize] = local.len() as u32;
            local.push(Local {
                position: m.q.inverse_transform_vector(&r),
                surface: m.q.inverse_transform_vector(&sp),
                normal: m.q.inverse_transform_vector(&n),
            });
        }
        let n = bodies.len();
        let poses: Vec<_> = bodies.iter().map(|b| (b.now.c, b.now.q)).collect();
        let surface = case
            .surface_loads()
            .then(|| SurfacePressure::new(case, solver, &poses))
            .transpose()?;
        Ok(RigidBodies {
            bodies,
            header: COLUMNS.iter().map(|c| c.to_string()).collect(),
            slot,
            local,
            gravity: Vector3::new(0.0, 0.0, -case.fluid.gravity),
            symmetric: case.symmetry_y0,
            interval: case.output.gauge_interval,
            next: 0.0,
            loads: Vec::with_capacity(n),
            centres: Vec::with_capacity(n),
            acc: Vec::with_capacity(n),
            surface,
        })
    }

    /// Linear and angular accelerations of each body under the fluid's loads now, about the
    /// centres `now.c`.
    fn accelerations(&mut self, v: &StepView<'_>) {
        self.centres.clear();
        self.centres
            .extend(self.bodies.iter().map(|b| -> [f64; 3] { b.now.c.into() }));
        v.body_loads(&self.centres, &mut self.loads);
        if let Some(sp) = &mut self.surface {
            let poses = self.bodies.iter().map(|b| (b.now.c, b.now.q));
            sp.add(v, poses, &mut self.loads);
        }
        let g = self.gravity;
        let f = if self.symmetric { 2.0 } else { 1.0 };
        self.acc.clear();
        let time = v.time;
        let acc = self.bodies.iter_mut().zip(&self.loads).map(|(b, l)| {
            b.load = BodyLoad {
                force: l.force.map(|c| f * c),
                moment: l.moment.map(|c| f * c),
            };
            if self.symmetric {
                // The whole body's y force, roll and yaw moments vanish by symmetry (its half
                // feels them: the other half's would cancel them).
                b.load.force[1] = 0.0;
                b.load.moment[0] = 0.0;
                b.load.moment[2] = 0.0;
            }
            // Held until its release: the loads are still summed and written.
            if time < b.release {
                return (Vector3::zeros(), Vector3::zeros());
            }
            let force = Vector3::from(b.load.force) + b.mass * g + b.force;
            let a = (force / b.mass).component_mul(&b.free_lin);
            let r = b.now.q.to_rotation_matrix();
            let inertia = r.matrix() * b.inertia * r.matrix().transpose();
            let w = b.now.w;
            let torque = Vector3::from(b.load.moment) - w.cross(&(inertia * w));
            let alpha = inertia
                .try_inverse()
                .map_or(Vector3::zeros(), |inv| inv * torque)
                .component_mul(&b.free_ang);
            (a, alpha)
        });
        self.acc.extend(acc);
    }

    /// Places every body particle rigidly at its body's state now.
    fn place(&self, v: &mut StepView<'_>) {
        for i in 0..v.len() {
            let k = v.body[i] as usize;
            if v.body[i] == NO_BODY || k >= self.bodies.len() || !v.role[i].is_solid() {
                continue;
            }
            let j = self.slot[v.id[i] as usize];
            debug_assert!(
                j != u32::MAX,
                "body particle {} has no body-frame place",
                v.id[i]
            );
            let m = &self.bodies[k].now;
            let loc = &self.local[j as usize];
            let arm = m.q.transform_vector(&loc.position);
            let p = m.c + arm;
            let u = m.v + m.w.cross(&arm);
            v.x[i] = p.x;
            v.z[i] = p.z;
            v.vx[i] = u.x as f32;
            v.vz[i] = u.z as f32;
            if v.dim3 {
                v.y[i] = p.y;
                v.vy[i] = u.y as f32;
            }
            v.surface[i] = (m.c + m.q.transform_vector(&loc.surface)).into();
            v.normal[i] = m.q.transform_vector(&loc.normal).map(|c| c as f32).into();
        }
    }

    fn sample(&self, b: &Body, time: f64) -> BodySample {
        let (roll, pitch, yaw) = b.now.q.euler_angles();
        BodySample {
            time,
            position: b.now.c.into(),
            rotation: [roll, pitch, yaw],
            velocity: b.now.v.into(),
            angular_velocity: b.now.w.into(),
            force: b.load.force,
            moment: b.load.moment,
        }
    }
}

/// The state a prescribed motion gives at time t.
fn follow(m: &PrescribedMotion, t: f64) -> Motion {
    let (p, r, v, rate) = m.at(t);
    Motion {
        c: Vector3::from(p),
        v: Vector3::from(v),
        q: attitude(r),
        w: Vector3::from(rate),
    }
}

impl Effect for RigidBodies {
    /// Each body's axes from its CG, 0.1 m long: x (kind 1, towards the stern of a hull whose
    /// bow points to -x), y (2), z (3); a pitch or a heave shows as the axes move.
    fn markers(&self) -> Vec<super::Marker> {
        self.bodies
            .iter()
            .flat_map(|b| {
                let c = b.now.c;
                (0..3).map(move |k| {
                    let mut e = Vector3::zeros();
                    e[k] = 0.1;
                    let tip = c + b.now.q * e;
                    super::Marker {
                        name: b.name.clone(),
                        from: [c.x, c.y, c.z],
                        to: [tip.x, tip.y, tip.z],
                        kind: k as u8 + 1,
                    }
                })
            })
            .collect()
    }

    fn name(&self) -> String {
        format!("rigid_bodies({})", self.bodies.len())
    }

    /// Kinetic (translation and rotation about the CG), gravity's potential from `z_ref` and the
    /// constant external force's potential (-F . c) of every body. With the symmetry plane the
    /// fluid simulated is the half and the body's mass is the whole hull's: half of it, so that
    /// it adds to the half's fluid energy.
    fn energy(&self, z_ref: f64) -> f64 {
        let share = if self.symmetric { 0.5 } else { 1.0 };
        let e: f64 = self
            .bodies
            .iter()
            .map(|b| {
                let m = &b.now;
                let r = m.q.to_rotation_matrix();
                let inertia = r.matrix() * b.inertia * r.matrix().transpose();
                let lift = Vector3::new(0.0, 0.0, z_ref);
                0.5 * b.mass * m.v.norm_squared() + 0.5 * m.w.dot(&(inertia * m.w))
                    - b.mass * self.gravity.dot(&(m.c - lift))
                    - b.force.dot(&(m.c - lift))
            })
            .sum();
        share * e
    }

    fn tables(&self) -> Vec<Table<'_>> {
        self.bodies
            .iter()
            .map(|b| Table {
                file: format!("body_{}.csv", b.name),
                header: &self.header,
                rows: &b.rows,
            })
            .collect()
    }

    fn save(&self) -> EffectState {
        let mut scalars = vec![self.next];
        for b in &self.bodies {
            let m = &b.now;
            let q = m.q.quaternion().coords;
            scalars.extend(m.c.iter().chain(&m.v).chain(q.iter()).chain(&m.w));
        }
        let rows = self
            .bodies
            .iter()
            .enumerate()
            .flat_map(|(k, b)| {
                b.rows.iter().map(move |r| {
                    let mut row = vec![k as f64];
                    row.extend(r);
                    row
                })
            })
            .collect();
        EffectState { rows, scalars }
    }

    fn restore(&mut self, state: EffectState) {
        let s = &state.scalars;
        self.next = s.first().copied().unwrap_or(0.0);
        for (k, b) in self.bodies.iter_mut().enumerate() {
            let o = 1 + 13 * k;
            if s.len() < o + 13 {
                break;
            }
            let v3 = |a: usize| Vector3::new(s[a], s[a + 1], s[a + 2]);
            let q = nalgebra::Quaternion::new(s[o + 9], s[o + 6], s[o + 7], s[o + 8]);
            b.now = Motion {
                c: v3(o),
                v: v3(o + 3),
                q: UnitQuaternion::new_unchecked(q),
                w: v3(o + 10),
            };
            b.start = b.now;
            b.rows = state
                .rows
                .iter()
                .filter(|r| r.first() == Some(&(k as f64)))
                .map(|r| r[1..].to_vec())
                .collect();
        }
    }

    fn before_predictor(&mut self, v: &mut StepView<'_>) {
        self.accelerations(v);
        let half = 0.5 * v.dt;
        for (b, &(a, alpha)) in self.bodies.iter_mut().zip(&self.acc) {
            b.start = b.now;
            if let Some(m) = &b.prescribed {
                b.now = follow(m, v.time + half);
                continue;
            }
            let s = b.start;
            b.now = Motion {
                c: s.c + half * s.v,
                v: s.v + half * a,
                q: UnitQuaternion::from_scaled_axis(half * s.w) * s.q,
                w: s.w + half * alpha,
            };
        }
        self.place(v);
    }

    fn before_corrector(&mut self, v: &mut StepView<'_>) {
        self.accelerations(v);
        let dt = v.dt;
        for (b, &(a, alpha)) in self.bodies.iter_mut().zip(&self.acc) {
            if let Some(m) = &b.prescribed {
                b.now = follow(m, v.time + dt);
                continue;
            }
            let s = b.start;
            let (vel, w) = (s.v + dt * a, s.w + dt * alpha);
            b.now = Motion {
                c: s.c + 0.5 * dt * (s.v + vel),
                v: vel,
                q: UnitQuaternion::from_scaled_axis(0.5 * dt * (s.w + w)) * s.q,
                w,
            };
        }
        self.place(v);
    }

    fn after_step(&mut self, s: &Solver, _changes: &mut Changes) {
        if s.time + 1e-12 < self.next {
            return;
        }
        for k in 0..self.bodies.len() {
            let row = self.sample(&self.bodies[k], s.time).values().to_vec();
            let b = &mut self.bodies[k];
            b.rows.push(row);
        }
        self.next = if self.interval > 0.0 {
            crate::output::next_multiple(s.time, self.interval)
        } else {
            s.time
        };
    }
}
