//! The f64 reference of reduced-coordinate articulated-body dynamics (also runs in f32).
