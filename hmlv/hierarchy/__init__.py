"""The hierarchy of the thesis: layered MLNs, interface function, decision, active vision.

Modules (each with one job):

* :mod:`~hmlv.hierarchy.manifest` -- a model directory's ``manifest.json``;
* :mod:`~hmlv.hierarchy.layermodel` -- parse and check the layer ``.mln`` files;
* :mod:`~hmlv.hierarchy.problem` -- one layer's constants, evidence and candidates;
* :mod:`~hmlv.hierarchy.routines` -- visual routines by the manifest's names;
* :mod:`~hmlv.hierarchy.engine` -- in-process inference of one layer;
* :mod:`~hmlv.hierarchy.interface` -- thresholding (eqs. 3.7-3.8) and min-max weights;
* :mod:`~hmlv.hierarchy.runner` -- layers 1..N on layer-0 evidence;
* :mod:`~hmlv.hierarchy.decision` -- priors, regions of interest, final MAP over labels;
* :mod:`~hmlv.hierarchy.active` -- active vision (relaxed layer 0 on regions, merged);
* :mod:`~hmlv.hierarchy.layerfiles` -- ``--keep-layers`` files;
* :mod:`~hmlv.hierarchy.annotate`, :mod:`~hmlv.hierarchy.batch` -- pictures, many images;
* :mod:`~hmlv.hierarchy.api` -- :func:`hmlv.detect`.

Nothing is imported here, so ``import hmlv.hierarchy.interface`` stays light.
"""
