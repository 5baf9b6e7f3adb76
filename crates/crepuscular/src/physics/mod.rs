//! CPU physics: the f64 reference integrator of Eq. (1) with exact ray-cast visibility, the
//! BVH it casts rays against, the analytic airlight model, and the Gauss–Kronrod quadrature
//! both integrate with.
//!
//! Follows the thesis's Eq. 1 (Lin), Sun et al. 2005 for the airlight and QUADPACK (Piessens et al.
//! 1983) for the quadrature.

pub mod airlight;
pub mod bvh;
pub mod quadrature;
pub mod reference;
