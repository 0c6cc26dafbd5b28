-- The tactic language in Neovim: `tactic lsp` for *.tactic and *.scene files, no plugin needed.
-- Works on Neovim 0.7 (Debian 12's 0.7.2: vim.lsp.start_client + buf_attach_client) and on current releases
-- (vim.lsp.start, which reuses the running server). Copy this file to ~/.config/nvim/plugin/tactic.lua.
-- `tactic` must be on the PATH Neovim sees (or set vim.g.tactic_cmd = { "/path/to/venv/bin/tactic", "lsp" }).
vim.api.nvim_create_autocmd({ "BufRead", "BufNewFile" }, {
  pattern = { "*.tactic", "*.scene" },
  callback = function(args)
    vim.bo[args.buf].filetype = "tactic"
    vim.bo[args.buf].commentstring = "# %s"
    local config = { name = "tactic", cmd = vim.g.tactic_cmd or { "tactic", "lsp" }, root_dir = vim.fn.getcwd(),
                     flags = { debounce_text_changes = 0 } } -- send each edit at once (the server is quick)
    if vim.lsp.start then -- Neovim 0.8 and later
      vim.lsp.start(config)
    else -- Neovim 0.7: one client for every tactic buffer
      local client = vim.g.tactic_client and vim.lsp.get_client_by_id(vim.g.tactic_client)
      if not client or client.is_stopped() then
        vim.g.tactic_client = vim.lsp.start_client(config)
      end
      vim.lsp.buf_attach_client(args.buf, vim.g.tactic_client)
    end
  end,
})
