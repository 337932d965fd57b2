"""pytest plugin: MCAP recording around node tests (filled in by the simulator work)."""
