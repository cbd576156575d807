"""What replaces a launch package: the graph runner, the MCAP recorder node, the `uvms` command."""
