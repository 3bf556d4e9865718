# graspflow_refine: see issues; sources are added as the module grows.
