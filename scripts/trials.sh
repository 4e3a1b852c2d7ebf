# Sourced by scripts/results.sh and scripts/self_runs.sh: sets `trials` to every labelled trial of one subject in
# "$t" (the trials folder): the two-player tennis file needs --subject, and S09 is raw, unlabelled.
trials=()
for f in "$t"/*; do
  case "$f" in
    *S09_KneeltoRun02*|*2players*) ;;
    *) trials+=("$f") ;;
  esac
done
