"""What every stack node shares: parameters, QoS, the wire codec, inboxes, scheduling, the runtime."""
