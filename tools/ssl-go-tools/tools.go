//go:build tools

// Package tools pins the league's SSL log tools (RoboCup-SSL/ssl-go-tools) that the tests use as peers:
// .ci/run installs them from the Go module proxy with `go install` in this module (see README.md here).
package tools

import (
	_ "github.com/RoboCup-SSL/ssl-go-tools/cmd/ssl-log-converter"
	_ "github.com/RoboCup-SSL/ssl-go-tools/cmd/ssl-log-player"
	_ "github.com/RoboCup-SSL/ssl-go-tools/cmd/ssl-log-recorder"
)
