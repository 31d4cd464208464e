"""Evolution on the device: the algorithms registry (`algorithms`), what each repeat runs with (`settings`), one
jitted generation of every repeat (`generation`) and checkpoints (`checkpoint`)."""
