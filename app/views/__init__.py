"""Scene and panel builders: they draw graspcore results and never compute geometry."""
