"""The hostile-input corpus (issue 17): every input generated in code, nothing binary committed."""
