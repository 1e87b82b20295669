//! Finite elements of one body: meshes ([`mesh`]), the thermo-elastic material
//! ([`material`]), the body formulations (plane strain, plane stress,
//! axisymmetric: [`formulation`]), element matrices ([`element`]) and their
//! global assembly into sparse matrices ([`assembly`], [`sparse`]).

pub mod assembly;
pub mod element;
pub mod formulation;
pub mod material;
pub mod mesh;
pub mod sparse;
