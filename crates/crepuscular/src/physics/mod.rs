//! CPU physics: the f64 reference integrator of Eq. (1) with exact ray-cast visibility, and the
//! BVH it casts rays against.

pub mod airlight;
pub mod bvh;
pub mod reference;
