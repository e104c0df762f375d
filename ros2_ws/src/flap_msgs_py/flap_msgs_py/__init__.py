"""Interface contract of the flapping-wing stack: topic names, QoS, frames, joint names, conversions, config loading, graph launcher, MCAP bag writer/reader."""
