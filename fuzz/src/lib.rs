//! The fuzz targets of roomlayout's readers (see `targets`), for the AFL++ harness
//! `fuzz_reader` and the seed writer `make_corpus`.

pub mod targets;
