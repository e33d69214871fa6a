//! Particle roles: what the core does with each particle. The sort, the pair loop's blocks and
//! the integration dispatch on the role (docs/solver.md, "Roles").
//!
//! | role          | pair loop (its own sums)                     | integration                      |
//! |---------------|----------------------------------------------|----------------------------------|
//! | fluid         | momentum, continuity, diffusion vs everyone  | Symplectic, all fields           |
//! | inlet buffer  | none (the open boundary imposes v, rho)      | position by its velocity only    |
//! | outlet buffer | none (the open boundary imposes v, rho)      | position by its velocity only    |
//! | level buffer  | none (the other level imposes v, rho)        | position by its velocity only    |
//! | body          | continuity and the fluid's force, vs fluid   | density; moved by its body       |
//! | wall          | continuity vs fluid                          | density only (fixed)             |
//!
//! Fluid and the three buffers are the *fluid phase*: they are every particle's candidates and take
//! part in the density diffusion. Walls and bodies (the *solid* roles) only meet the fluid phase:
//! between two solid particles the terms the core computes vanish or are not wanted (DBC, as in
//! DualSPHysics). A second resolution level is another solver (levels.rs): its fluid is fluid,
//! and the level buffer holds the particles that carry the other level's water into its support.
//! The discriminants are the checkpoints' encoding: a new role goes at the end.

use flume_schema::particles::ParticleKind;
use serde::{Deserialize, Serialize};

#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize,
)]
#[repr(u8)]
pub enum Role {
    #[default]
    Fluid = 0,
    InletBuffer = 1,
    OutletBuffer = 2,
    Body = 3,
    Wall = 4,
    /// The shell beside a resolution level's own region whose particles take the other level's
    /// velocity and density (levels.rs, effects/refinement.rs).
    LevelBuffer = 5,
}

/// What a role's blocks compute in the pair loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BlockWork {
    /// Momentum (pressure, viscosity, gravity), continuity and diffusion against every candidate.
    Full,
    /// Continuity and the fluid's force per unit mass (no gravity), against the fluid phase.
    ContinuityAndForce,
    /// As `ContinuityAndForce` without the pressure term: the viscous force only (bodies whose
    /// pressure load is integrated over their surface, effects/surface_pressure.rs).
    ContinuityAndViscousForce,
    /// Continuity against the fluid phase.
    Continuity,
    /// Nothing: an effect sets the particle's fields.
    Nothing,
}

impl Role {
    /// Every role, in discriminant order: `Role::ALL.map(f)[r as usize]` is `f(r)`.
    pub const ALL: [Role; 6] = [
        Role::Fluid,
        Role::InletBuffer,
        Role::OutletBuffer,
        Role::Body,
        Role::Wall,
        Role::LevelBuffer,
    ];
    /// Every role in the sort's order: the fluid phase first (`Classes`).
    pub const SORT_ORDER: [Role; 6] = [
        Role::Fluid,
        Role::InletBuffer,
        Role::OutletBuffer,
        Role::LevelBuffer,
        Role::Body,
        Role::Wall,
    ];
    pub const COUNT: usize = 6;

    pub fn from_kind(k: ParticleKind) -> Role {
        match k {
            ParticleKind::Fluid => Role::Fluid,
            ParticleKind::Wall => Role::Wall,
            ParticleKind::Body => Role::Body,
            ParticleKind::InletBuffer => Role::InletBuffer,
            ParticleKind::OutletBuffer => Role::OutletBuffer,
            ParticleKind::LevelBuffer => Role::LevelBuffer,
        }
    }

    pub fn kind(self) -> ParticleKind {
        match self {
            Role::Fluid => ParticleKind::Fluid,
            Role::Wall => ParticleKind::Wall,
            Role::Body => ParticleKind::Body,
            Role::InletBuffer => ParticleKind::InletBuffer,
            Role::OutletBuffer => ParticleKind::OutletBuffer,
            Role::LevelBuffer => ParticleKind::LevelBuffer,
        }
    }

    /// Fluid and buffers: candidates of every particle, with density diffusion between them.
    #[inline]
    pub fn fluid_phase(self) -> bool {
        !matches!(self, Role::Body | Role::Wall)
    }

    /// Integrated by the fluid equations (momentum and continuity).
    #[inline]
    pub fn is_fluid(self) -> bool {
        self == Role::Fluid
    }

    /// Walls and bodies: boundary particles (DBC density, a normal and a surface point for mDBC).
    #[inline]
    pub fn is_solid(self) -> bool {
        !self.fluid_phase()
    }

    pub fn block_work(self) -> BlockWork {
        match self {
            Role::Fluid => BlockWork::Full,
            Role::InletBuffer | Role::OutletBuffer | Role::LevelBuffer => BlockWork::Nothing,
            Role::Body => BlockWork::ContinuityAndForce,
            Role::Wall => BlockWork::Continuity,
        }
    }

    /// Whether the particle's speed bounds the time step (everything that moves).
    #[inline]
    pub fn moves(self) -> bool {
        self != Role::Wall
    }
}

/// The sort classes of a scene: one per role present, in role order, so that a scene without
/// buffers or bodies sorts and searches exactly two classes (fluid, wall) and pays nothing for
/// the roles it lacks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Classes {
    /// Class of each role (meaningful for the roles present).
    pub of_role: [u8; Role::COUNT],
    /// Role of each class.
    pub role: [Role; Role::COUNT],
    /// Number of classes.
    pub count: usize,
    /// The first `fluid_phase` classes are the fluid phase.
    pub fluid_phase: usize,
}

impl Classes {
    /// The classes of the roles for which `present` (indexed by discriminant) is true.
    pub fn new(present: [bool; Role::COUNT]) -> Classes {
        let mut c = Classes {
            of_role: [0; Role::COUNT],
            role: [Role::Wall; Role::COUNT],
            count: 0,
            fluid_phase: 0,
        };
        for r in Role::SORT_ORDER {
            if present[r as usize] {
                c.of_role[r as usize] = c.count as u8;
                c.role[c.count] = r;
                c.count += 1;
                if r.fluid_phase() {
                    c.fluid_phase += 1;
                }
            }
        }
        c
    }

    /// The classes of the roles in `roles`.
    pub fn of(roles: &[Role]) -> Classes {
        let mut present = [false; Role::COUNT];
        for &r in roles {
            present[r as usize] = true;
        }
        Classes::new(present)
    }

    pub fn has(&self, r: Role) -> bool {
        let c = self.of_role[r as usize] as usize;
        c < self.count && self.role[c] == r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classes_follow_the_roles_present_fluid_phase_first() {
        let c = Classes::of(&[Role::Wall, Role::Fluid, Role::Wall]);
        assert_eq!((c.count, c.fluid_phase), (2, 1));
        assert_eq!(c.role[..2], [Role::Fluid, Role::Wall]);
        assert!(c.has(Role::Wall) && !c.has(Role::Body));
        let c = Classes::of(&[Role::Body, Role::OutletBuffer, Role::Fluid, Role::Wall]);
        assert_eq!((c.count, c.fluid_phase), (4, 2));
        assert_eq!(
            c.role[..4],
            [Role::Fluid, Role::OutletBuffer, Role::Body, Role::Wall]
        );
        assert_eq!(c.of_role[Role::Body as usize], 2);
        for r in Role::ALL {
            assert_eq!(Role::from_kind(r.kind()), r);
        }
    }

    #[test]
    fn all_is_in_discriminant_order_and_the_sort_puts_the_fluid_phase_first() {
        // Arrays indexed by `role as usize` are built as `Role::ALL.map(..)` (the solver's
        // block work, the sort's classes): with the level buffer first put before the body in
        // ALL, bodies computed nothing and a hull fell through the water.
        for (k, r) in Role::ALL.iter().enumerate() {
            assert_eq!(*r as usize, k);
        }
        let n = Role::SORT_ORDER.iter().filter(|r| r.fluid_phase()).count();
        assert!(Role::SORT_ORDER[..n].iter().all(|r| r.fluid_phase()));
        let c = Classes::of(&Role::ALL);
        assert_eq!((c.count, c.fluid_phase), (Role::COUNT, 4));
        assert_eq!(c.role, Role::SORT_ORDER);
    }
}
