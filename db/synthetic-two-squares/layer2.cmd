hmlv infer -i layer2.mln -e layer2.db -r layer2.result -q square,triangle,cone,cylinder -queryEvidence -bp
