"""Support for the test suites and benchmarks: real services started on loopback when none is running."""
