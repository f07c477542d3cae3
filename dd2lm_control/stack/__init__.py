"""The stack launcher (`dd2lm stack`), its run summary and command provenance labels."""
