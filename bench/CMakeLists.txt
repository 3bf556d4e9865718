# graspflow_bench: see issues; sources are added as the module grows.
