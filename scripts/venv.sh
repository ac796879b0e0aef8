# Sourced by setup.sh, test.sh and main.sh from the repository root: FSW_VENV, the absolute path
# of the venv they use. .venv holds the versions of constraints.txt; with FSW_LATEST=1 it is
# .venv-latest, holding the newest versions the package indexes serve. FSW_VENV=DIR picks another.
if [ "${FSW_LATEST:-0}" = 1 ]; then
  FSW_VENV=${FSW_VENV:-.venv-latest}
else
  FSW_VENV=${FSW_VENV:-.venv}
fi
FSW_VENV=$(realpath -m "$FSW_VENV")
export FSW_VENV
