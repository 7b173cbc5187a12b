hmlv infer -i layer3.mln -e layer3.db -r layer3.result -q trainBody -queryEvidence -bp
