"""A 1-D gas along the flow axis coupled to the grains (issue 27; docs/gas.md): drag laws
(:mod:`granwaves.gas.drag`), the gas column on cells (:mod:`granwaves.gas.column`) and
the forces it puts on the grains (:mod:`granwaves.gas.coupling`)."""
