hmlv infer -i layer1.mln -e layer1.db -r layer1.result -q lstructure,triangletwosides,cylLines,cylSectors -queryEvidence -bp
