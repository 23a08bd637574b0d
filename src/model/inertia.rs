//! Inertia tensors of primitive shapes.
