//! Allometric scaling of bird dimensions from body mass.
