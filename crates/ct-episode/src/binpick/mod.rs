//! The bin-picking cell: the KR16 with a vacuum cup empties a bin of heaped polyhedra located
//! by active depth from defocus (bin-picking paper).

pub mod faces;
