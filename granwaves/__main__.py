from granwaves.cli import console

console()
