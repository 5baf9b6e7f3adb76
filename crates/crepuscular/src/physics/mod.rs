//! CPU physics: the f64 reference integrator of Eq. (1) with exact ray-cast visibility, the
//! BVH it casts rays against, the analytic airlight model, sunlight in a fog box in closed form,
//! and the Gauss–Kronrod quadrature they integrate with.
//!
//! Follows the thesis's Eq. 1 (Lin), Sun et al. 2005 for the airlight and QUADPACK (Piessens et al.
//! 1983) for the quadrature; the sunlight closed form is ours (docs/ALGORITHM.md).

pub(crate) mod airlight;
pub(crate) mod bvh;
pub(crate) mod quadrature;
pub mod reference;
pub(crate) mod sunlight;
