"""The design loop (pure numpy/scipy, no ROS): NSGA-II and its improved form (:mod:`.nsga2`, the
loop, built from :mod:`.problem`, :mod:`.operators`, :mod:`.local_search`, :mod:`.survival`,
:mod:`.pruning`, :mod:`.hypervolume` and :mod:`.result`), the ZDT test problems (:mod:`.zdt`), the
suspension problem (:mod:`.suspension_opt`, set up by :mod:`.problem_spec`; its front clustered
and a design chosen by :mod:`.compromise`, rounded by :mod:`.rounding`, written by
:mod:`.design_files`) and its evaluation on a Dask cluster (:mod:`.dask_eval`)."""
