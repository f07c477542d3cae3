"""The stack launcher (`dd2lm stack`) and its run summary."""
