//! The I-VF workbench's measuring instruments, apart from the `ivf` binary that drives them:
//! the experiment and latency instruments ([`experiment`], [`latency_run`]), sweeps
//! ([`sweep`]), the workloads ([`states`]) and fault injection ([`stress`]). What they write
//! and how (the rows, the manifests, the one output policy, the errors by cause) is
//! `ivf-results`'.

pub mod bench_problems;
pub mod experiment;
pub mod export;
pub mod latency;
pub mod latency_run;
pub mod states;
pub mod stress;
pub mod sweep;
