"""``granwaves calibrate``: infer what a paper or an experiment left unstated.

A targets file (:mod:`granwaves.calibrate.targets`) lists measured observables, each at
its scenario point with its value and error; one or more ordinary sweep files span the
parameters to infer. Every target is evaluated on every parameter point from the runs
of its scenario point (:mod:`granwaves.calibrate.observables`), scored by chi2
(:mod:`granwaves.calibrate.chi2`), and the points within a documented delta-chi2 of the
minimum form the best region (:mod:`granwaves.calibrate.workflow` ties it together).
"""
