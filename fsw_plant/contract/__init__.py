"""The graph's contract and plumbing, shared by every node: topics, types, frames and QoS,
the wire codec, sample checks, units, parameter specs, lifecycle and diagnostics."""
