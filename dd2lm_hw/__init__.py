"""dd2lm_hw: the hardware interface over a DAQ backend or the simulated arm."""
