"""crowdbench's built-in planners, registered through the ``crowdbench.planners`` entry points."""
